#pragma once
// Scan Context (Kim & Kim, IROS 2018): a training-free LiDAR place descriptor. A scan becomes a
// rings x sectors polar grid holding the maximum point height per bin; the ring key (mean of each
// ring) is rotation-invariant and finds candidates in a kd-tree; candidates are ranked by the
// column-shift distance (best yaw alignment of the sector columns, mean cosine distance).
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "common/core/Types.hpp"
#include "common/map/PlaceIndex.hpp"

namespace coral {

struct ScanContextConfig {
    int rings = 20;
    int sectors = 60;
    double max_range_m = 80.0;
    double lidar_height_m = 2.0;  // added to z so that ground-level bins are positive
    int num_candidates = 10;      // ring-key kd-tree candidates per query
};

struct ScanContext {
    Eigen::MatrixXf grid;      // rings x sectors, max height per bin, 0 = empty
    Eigen::VectorXf ring_key;  // rings, mean of each ring
};

ScanContext MakeScanContext(const LidarCloud& cloud, const ScanContextConfig& config);

// Column-shift distance in 0..1 (Eq. 5-6 of the paper): the minimum over sector shifts of the
// mean cosine distance between non-empty columns. best_shift (optional) returns the shift of b
// (in sectors) that aligns it with a, i.e. a yaw estimate.
double ScanContextDistance(const ScanContext& a, const ScanContext& b, int* best_shift = nullptr);

class ScanContextDatabase {
  public:
    explicit ScanContextDatabase(const ScanContextConfig& config);
    ~ScanContextDatabase();
    ScanContextDatabase(ScanContextDatabase&&) noexcept;
    ScanContextDatabase& operator=(ScanContextDatabase&&) noexcept;

    // Replaces the database and builds the ring-key kd-tree.
    void Build(std::vector<ScanContext> scans);
    // Best k places by column-shift distance among max(num_candidates, k) ring-key candidates
    // (the paper uses the top 1 of 10; more candidates are taken only so recall@N > 10 is defined).
    std::vector<Match> Query(const ScanContext& query, int k) const;
    size_t size() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace coral
