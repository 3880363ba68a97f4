#pragma once
// Doubles for tests that run coral::server::Server in-process: a model whose descriptor is the
// scaled position (so the nearest place in descriptor space is the nearest place) and maps of
// places along a line.
#include <chrono>
#include <string>
#include <thread>

#include "common/map/PlaceMap.hpp"
#include "common/net/DescriptorModel.hpp"

namespace coral::testing {

constexpr int kFakeDim = 4;

inline Descriptor DescriptorAt(const Eigen::Vector3d& p) {
    return {static_cast<float>(p.x() * 0.01), static_cast<float>(p.y() * 0.01),
            static_cast<float>(p.z() * 0.01), 1.f};
}

class FakeModel : public DescriptorModel {
  public:
    explicit FakeModel(std::chrono::milliseconds per_batch) : per_batch_(per_batch) {
        info_.descriptor_dim = kFakeDim;
        info_.fingerprint = "fake-model-1";
    }
    const ModelInfo& info() const override { return info_; }
    // (Overrides DescriptorModel::Save where the interface has it.)
    Status Save(const std::string&) const { return Status::Internal("a test double is not saved"); }
    Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch) const override {
        std::this_thread::sleep_for(per_batch_);
        std::vector<Descriptor> out;
        for (const auto* obs : batch) out.push_back(DescriptorAt(obs->T_world_lidar.translation()));
        return out;
    }

  private:
    ModelInfo info_;
    std::chrono::milliseconds per_batch_;
};

inline Eigen::Isometry3d At(double x, double y) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() << x, y, 0;
    return T;
}

// Places every 10 m along x (offset_y moves the whole map sideways).
inline PlaceMap LineMap(int n, double offset_y, const std::string& fingerprint = "fake-model-1") {
    PlaceMap map;
    map.descriptor_dim = kFakeDim;
    map.model_fingerprint = fingerprint;
    map.places.reserve(n);
    for (int i = 0; i < n; ++i) {
        Place p;
        p.T_world_lidar = At(10.0 * i, offset_y);
        p.descriptor = DescriptorAt(p.T_world_lidar.translation());
        p.run = "line";
        p.frame = i;
        map.places.push_back(p);
    }
    return map;
}

}  // namespace coral::testing
