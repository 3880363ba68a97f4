#pragma once
// Which samples show the same place (paper Sec. IV: positives within 10 m and 30 deg of
// heading, negatives beyond 50 m), from ground-truth poses. Samples of different datasets are
// different worlds and always negatives of each other.
#include <vector>

#include "tools/train/Samples.hpp"
#include "tools/train/TrainConfig.hpp"

namespace coral::train {

class PlaceGraph {
  public:
    PlaceGraph(const std::vector<SampleMeta>& meta, const TupleConfig& config);

    const std::vector<int>& Positives(int i) const { return positives_[i]; }
    bool IsNegative(int i, int j) const;
    // Samples with at least one positive: the anchors of training tuples.
    const std::vector<int>& Anchors() const { return anchors_; }
    double Distance(int i, int j) const;

  private:
    const std::vector<SampleMeta>& meta_;
    TupleConfig config_;
    std::vector<Eigen::Vector2d> xy_;
    std::vector<double> yaw_;
    std::vector<std::vector<int>> positives_;
    std::vector<int> anchors_;
};

}  // namespace coral::train
