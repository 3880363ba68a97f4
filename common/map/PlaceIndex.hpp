#pragma once
// Nearest-neighbour search over a map's descriptors: exact linear search or a FLANN index,
// chosen by map size or config. FLANN stays inside the .cpp.
#include <memory>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"

namespace coral {

struct IndexConfig {
    std::string kind = "auto";          // auto | linear | kmeans | kdtree
    int auto_flann_min_places = 20000;  // auto: FLANN from this many places on
    int kmeans_branching = 32;
    int kmeans_iterations = 11;
    int checks = 1024;  // FLANN leaves checked per query
};

struct Match {
    int place = -1;        // index into PlaceMap::places
    float distance = 0.f;  // L2 distance between descriptors
};

class PlaceIndex {
  public:
    explicit PlaceIndex(const IndexConfig& config);
    ~PlaceIndex();
    PlaceIndex(PlaceIndex&&) noexcept;
    PlaceIndex& operator=(PlaceIndex&&) noexcept;

    // Builds the index over descriptors (each of length dim).
    Status Build(const std::vector<Descriptor>& descriptors, int dim);
    // Saves / loads the built FLANN index (no-op for linear); the descriptors must match.
    Status Save(const std::string& path) const;
    Status Load(const std::string& path, const std::vector<Descriptor>& descriptors, int dim);

    std::vector<Match> Query(const Descriptor& query, int k) const;
    size_t size() const;
    std::string kind() const;  // what was actually built

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace coral
