#pragma once
// Nearest-neighbour search over a map's descriptors: exact linear search, an inverted file
// (common/map/InvertedFile.hpp) or a FLANN index, chosen by map size or config. FLANN stays inside
// the .cpp.
#include <memory>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "common/map/PlaceMap.hpp"

namespace coral {

// Defaults chosen by bench/bench_index (docs/map.md has the figures).
struct IndexConfig {
    std::string kind = "auto";          // auto | linear | ivf | kmeans | kdtree
    int auto_flann_min_places = 20000;  // auto: the inverted file from this many places on
    int kmeans_branching = 32;
    int kmeans_iterations = 3;
    float kmeans_cb_index = 0.2f;  // cluster-boundary weight used while searching
    int kdtree_trees = 8;
    int checks = 512;    // FLANN leaves checked per query
    int ivf_lists = 0;   // inverted-file cells; 0: round(sqrt(places))
    int ivf_probes = 8;  // inverted-file cells scanned per query
    // fp32 | bf16: the cells' copy of the descriptors as they are, or in bfloat16 (half the
    // memory a query reads, 0.5 KiB less per place at 256-D; distances of the rounded values).
    std::string ivf_cells = "fp32";
    unsigned seed = 1;  // FLANN's random centre / split choice, the inverted file's sample

    // A kind this build knows and values the index can be built with; the message names the key.
    Status Validate() const;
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
    Status Build(const PlaceMap& map);
    // An independent copy (what a map that grows by a place is indexed from while the old one
    // keeps serving): exact search and the inverted file are copied, a FLANN index is rebuilt.
    Result<PlaceIndex> Copy() const;
    // Appends places: an inverted file files them into their nearest cells; the other kinds
    // rebuild over all places (the kind may change with size).
    Status Add(const std::vector<Descriptor>& descriptors);
    // Saves / loads the built index (no-op for linear); the descriptors must match.
    // The file is checksummed and records a CRC of the descriptors it was built over, so an
    // index saved for another map is rejected instead of returning wrong places.
    // A file larger than max_bytes is refused after reading only its header (it is read whole).
    Status Save(const std::string& path) const;
    Status Load(const std::string& path, const std::vector<Descriptor>& descriptors, int dim,
                uint64_t max_bytes = kDefaultMaxMapBytes);
    Status Load(const std::string& path, const PlaceMap& map,
                uint64_t max_bytes = kDefaultMaxMapBytes);

    // Best k places, nearest first (k is clipped to size()); empty if the query's length is wrong.
    // Query and QueryBatch are const and safe to call from several threads at once.
    std::vector<Match> Query(const Descriptor& query, int k) const;
    // Many queries at once (exact search uses one matrix product for all).
    std::vector<std::vector<Match>> QueryBatch(const std::vector<Descriptor>& queries, int k) const;
    size_t size() const;
    int dim() const;
    std::string kind() const;  // what was actually built: linear | ivf | kmeans | kdtree
    const IndexConfig& config() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// "<map>.index": where the built index of a map file lives.
std::string IndexPathFor(const std::string& map_path);

// Loads the index saved beside the map when it matches the descriptors and config kind, else
// builds it (and saves it when save_if_built, so the next start skips the build). A saved index
// that is unusable (damaged, stale, or larger than max_bytes) is ignored with a warning.
Result<PlaceIndex> LoadOrBuildIndex(const PlaceMap& map, const std::string& map_path,
                                    const IndexConfig& config, bool save_if_built,
                                    uint64_t max_bytes = kDefaultMaxMapBytes);

}  // namespace coral
