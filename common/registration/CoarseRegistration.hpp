#pragma once
// Coarse registration of two robot-centred elevation images: yaw from the angular correlation of
// their magnitude spectra (translation-free, so the robots may stand metres apart; a spectrum
// repeats every 180 degrees, so every yaw peak theta also gives theta + 180: reversed passes),
// then x/y for each yaw by phase correlation with sub-cell peak interpolation against the place's
// spectrum made once (PhaseCorrelation: theta + 180 from the same transform). Fourier-Mellin
// without the scale (Reddy & Chatterji 1996).
#include <vector>

#include "common/registration/HeightField.hpp"
#include "common/registration/Pose2.hpp"

namespace coral {

struct CoarseOptions {
    int angle_bins = 180;     // over 180 degrees: 1 degree per bin (sub-bin by a parabola)
    int yaw_peaks = 3;        // best angular peaks kept; each gives theta and theta + 180
    double min_radius = 2.0;  // spectrum band used [frequency bins]: below, the window dominates
    double max_radius_share = 0.45;  // of the image side
};

struct CoarseCandidate {
    Pose2 pose;              // query window -> place window
    double response = 0.0;   // phase-correlation peak (0..1, higher = sharper agreement)
    double yaw_score = 0.0;  // normalised angular correlation at this yaw (-1..1)
};

// What coarse registration needs of one image, made once per image (a query is compared with
// several places, a place with many queries).
struct CoarseView {
    CoarseView(const HeightField& field, const CoarseOptions& options = {});
    const HeightField* field;  // not owned
    cv::Mat zero_mean;         // mean-free heights, 0 where invalid
    cv::Mat spectrum;          // complex DFT of zero_mean times the Hann window
    cv::Mat polar;             // unit-norm log-magnitude spectrum on (radius, angle over 180 deg)
};

// Candidates sorted by response, best first. Both images need the same window geometry and
// views made with the same options.
std::vector<CoarseCandidate> CoarseRegister(const CoarseView& place, const CoarseView& query,
                                            const CoarseOptions& options = {});

// The query's zero-mean heights resampled into the place window's cells for a yaw, as the place
// would see them were the robots at the same spot (0 where the query has no data).
cv::Mat TurnedQuery(const CoarseView& place, const CoarseView& query, double yaw_rad);

}  // namespace coral
