#pragma once
// The reference map being served: an immutable map + index behind a shared_ptr that is swapped
// atomically, so queries keep using the old map until a new one is completely ready. LOAD runs
// in the background (read, validate, check the model fingerprint, build the index, swap); a
// failed load leaves the served map as it was.
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"

namespace coral::server {

struct ServedMap {
    PlaceMap map;
    PlaceIndex index;
    uint64_t version = 0;  // increases with every swap (load or added place)
    std::string path;      // file it came from ("" when built in memory)

    explicit ServedMap(const IndexConfig& config) : index(config) {}
};

class MapManager {
  public:
    MapManager(const IndexConfig& index, std::string model_fingerprint, int descriptor_dim);
    ~MapManager();  // waits for a running load

    // The current map, or null when none is loaded. Cheap; callers keep it for one batch.
    std::shared_ptr<const ServedMap> Current() const;
    // Loads, validates, indexes and swaps in `path` on the calling thread.
    Status Load(const std::string& path);
    // Starts Load on a background thread and calls done with its result there.
    // OVERLOADED when a load is already running.
    Status LoadAsync(const std::string& path, std::function<void(const Status&)> done);
    bool loading() const;
    // Blocks until a running background load (and its done callback) has finished.
    void WaitForLoad();
    // Writes the current map atomically; NO_MAP when there is none.
    Status Save(const std::string& path) const;
    // Appends a place (copy-on-write, index rebuilt) and swaps; returns its place id.
    // With no map loaded, starts an empty map for this model.
    Result<int> AddPlace(Place place);
    uint64_t version() const;
    const std::string& model_fingerprint() const { return model_fingerprint_; }

  private:
    Result<std::shared_ptr<ServedMap>> Prepare(PlaceMap map, const std::string& path) const;
    void Swap(std::shared_ptr<ServedMap> next);

    const IndexConfig index_config_;
    const std::string model_fingerprint_;
    const int descriptor_dim_;
    std::shared_ptr<const ServedMap> current_;  // accessed with std::atomic_load/store
    std::mutex swap_mutex_;                     // serialises swaps and version numbers
    uint64_t last_version_ = 0;
    mutable std::mutex load_mutex_;
    std::thread loader_;
    bool loading_ = false;
};

}  // namespace coral::server
