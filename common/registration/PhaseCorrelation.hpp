#pragma once
// Phase correlation of a turned query against a place whose windowed spectrum is made once
// (Kuglin & Hines 1975): the normalised cross-power spectrum's inverse has its peak at the shift.
// The same spectrum also gives the query turned by a further 180 degrees: in a centred window a
// half turn is the point reflection n -> N-1-n of every cell, and for a real image that is the
// conjugate spectrum times a phase ramp, so both halves of a yaw hypothesis cost one forward DFT.
// Sub-cell peaks and responses as OpenCV's phaseCorrelate (5 x 5 weighted centroid, response =
// the centroid window's sum / (rows cols)), whose inputs it would window in place.
#include <opencv2/core.hpp>

namespace coral {

struct PhaseShift {
    cv::Point2d shift;      // d (columns, rows): place(u) = query(u - d)
    double response = 0.0;  // 0..1, higher = sharper agreement
};

// The Hann window of a rows x cols image (made once per size and thread).
const cv::Mat& HannWindow(int rows, int cols);

// The complex DFT (CV_32FC2) of `image` (CV_32F) times the Hann window: what PhaseCorrelate takes.
cv::Mat WindowedSpectrum(const cv::Mat& image);

struct PhaseShiftPair {
    PhaseShift as_is;   // the query as given
    PhaseShift turned;  // the query reflected through the window's centre (turned by 180 deg)
};

// `query` and `place` from WindowedSpectrum of images of the same size.
PhaseShiftPair PhaseCorrelate(const cv::Mat& query, const cv::Mat& place);

}  // namespace coral
