#pragma once
// The reference map being served: an immutable map + index behind a shared_ptr that is swapped
// atomically, so queries keep using the old map until a new one is completely ready. LOAD runs
// in the background (read, validate, check the model fingerprint, build the index, swap); a
// failed load leaves the served map as it was. While a LOAD runs, ADD_CURRENT and SAVE are
// refused (OVERLOADED): the load's swap would discard an added place, and a SAVE would write
// the map that is about to be replaced.
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/map/PlaceStore.hpp"

namespace coral::server {

struct ServedMap {
    PlaceMapInfo info;  // dimension, model fingerprint, geometry window
    PlaceStore places;  // shared with the versions before and after (ADD_CURRENT)
    PlaceIndex index;
    uint64_t version = 0;  // increases with every swap (load or added place)
    std::string path;      // file it came from ("" when built in memory)

    explicit ServedMap(const IndexConfig& config) : index(config) {}
};

class MapManager {
  public:
    // Starts the background LOAD thread; throws std::system_error when it cannot (tests
    // substitute one that fails).
    using ThreadStarter = std::function<std::thread(std::function<void()>)>;
    static std::thread StartThread(std::function<void()> body) {
        return std::thread(std::move(body));
    }

    // max_file_bytes caps what a LOAD may read (map and index files; `map_max_bytes`).
    MapManager(const IndexConfig& index, std::string model_fingerprint, int descriptor_dim,
               uint64_t max_file_bytes = kDefaultMaxMapBytes,
               ThreadStarter start_thread = &MapManager::StartThread);
    ~MapManager();  // waits for a running load

    // The current map, or null when none is loaded. Cheap; callers keep it for one batch.
    std::shared_ptr<const ServedMap> Current() const;
    // Loads, validates, indexes and swaps in `path` on the calling thread.
    Status Load(const std::string& path);
    // Starts Load on a background thread and calls done with its result there.
    // OVERLOADED when a load is already running; INTERNAL when no thread can be started (the
    // manager then accepts the next LOAD).
    Status LoadAsync(const std::string& path, std::function<void(const Status&)> done);
    bool loading() const;
    // Blocks until a running background load (and its done callback) has finished.
    void WaitForLoad();
    // Writes the current map atomically; NO_MAP when there is none, OVERLOADED during a LOAD.
    Status Save(const std::string& path) const;
    // Appends a place and swaps; returns its place id. The new version shares the places and
    // the inverted file's cells with the old one (copying one chunk and one cell).
    // With no map loaded, starts an empty map for this model. OVERLOADED during a LOAD.
    // `window`: the geometry window of place.geometry (the map takes it when it has none; a
    // place whose window differs from the map's is kept without its geometry).
    Result<int> AddPlace(Place place, const GeometryWindow& window = {});
    uint64_t version() const;
    const std::string& model_fingerprint() const { return model_fingerprint_; }

  private:
    Result<std::shared_ptr<ServedMap>> Prepare(PlaceMap map, const std::string& path) const;
    void Swap(std::shared_ptr<ServedMap> next);

    const IndexConfig index_config_;
    const std::string model_fingerprint_;
    const int descriptor_dim_;
    const uint64_t max_file_bytes_;
    const ThreadStarter start_thread_;
    std::shared_ptr<const ServedMap> current_;  // accessed with std::atomic_load/store
    std::mutex swap_mutex_;                     // serialises swaps and version numbers
    uint64_t last_version_ = 0;
    mutable std::mutex load_mutex_;
    std::thread loader_;
    bool loading_ = false;
};

}  // namespace coral::server
