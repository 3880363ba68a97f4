#include "server/MapManager.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <system_error>

#include "server/Guard.hpp"

namespace coral::server {

MapManager::MapManager(const IndexConfig& index, std::string model_fingerprint, int descriptor_dim,
                       uint64_t max_file_bytes, ThreadStarter start_thread)
    : index_config_(index),
      model_fingerprint_(std::move(model_fingerprint)),
      descriptor_dim_(descriptor_dim),
      max_file_bytes_(max_file_bytes),
      start_thread_(std::move(start_thread)) {}

MapManager::~MapManager() { WaitForLoad(); }

void MapManager::WaitForLoad() {
    std::thread loader;
    {
        std::lock_guard<std::mutex> lock(load_mutex_);
        loader = std::move(loader_);
    }
    if (loader.joinable()) loader.join();
}

std::shared_ptr<const ServedMap> MapManager::Current() const { return std::atomic_load(&current_); }

uint64_t MapManager::version() const {
    auto map = Current();
    return map ? map->version : 0;
}

Result<std::shared_ptr<ServedMap>> MapManager::Prepare(PlaceMap map,
                                                       const std::string& path) const {
    if (map.model_fingerprint != model_fingerprint_) {
        return Status::BadInput("map " + path + " was built with model " + map.model_fingerprint +
                                ", the server runs model " + model_fingerprint_);
    }
    if (map.descriptor_dim != descriptor_dim_) {
        return Status::BadInput("map " + path + " has " + std::to_string(map.descriptor_dim) +
                                "-D descriptors, the model gives " +
                                std::to_string(descriptor_dim_));
    }
    auto next = std::make_shared<ServedMap>(index_config_);
    next->path = path;
    if (!map.places.empty()) {
        // An index saved beside the map file (by build-map or SAVE) is reused when it matches;
        // otherwise it is built here, off the serving path.
        Result<PlaceIndex> index =
            LoadOrBuildIndex(map, path, index_config_, false, max_file_bytes_);
        if (!index.ok())
            return Status::Internal("cannot index map " + path + ": " + index.status().message());
        next->index = std::move(index).value();
    }
    next->info = map;  // the header part
    next->places = PlaceStore(std::move(map.places));
    return next;
}

void MapManager::Swap(std::shared_ptr<ServedMap> next) {
    next->version = ++last_version_;
    std::atomic_store(&current_, std::shared_ptr<const ServedMap>(std::move(next)));
}

Status MapManager::Load(const std::string& path) {
    const auto start = std::chrono::steady_clock::now();
    // The loaders return statuses; an exception (out of memory building the index, ...) is
    // turned into one here, so a failed load always keeps the old map.
    Result<std::shared_ptr<ServedMap>> prepared = Status::Internal("not prepared");
    try {
        Result<PlaceMap> map = LoadPlaceMap(path, descriptor_dim_, max_file_bytes_);
        if (!map.ok()) return map.status();
        prepared = Prepare(std::move(map).value(), path);
    } catch (const std::bad_alloc&) {
        return Status::Internal("map " + path + ": out of memory while loading");
    } catch (const std::exception& e) {
        return Status::Internal("map " + path + ": " + e.what());
    }
    if (!prepared.ok()) return prepared.status();
    std::lock_guard<std::mutex> lock(swap_mutex_);
    const size_t places = (*prepared)->places.size();
    Swap(std::move(prepared).value());
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    spdlog::info("map {} loaded: {} places, version {}, {:.0f} ms", path, places, last_version_,
                 ms);
    return Status::Ok();
}

Status MapManager::LoadAsync(const std::string& path, std::function<void(const Status&)> done) {
    std::lock_guard<std::mutex> lock(load_mutex_);
    if (loading_) return Status::Overloaded("another map load is in progress");
    if (loader_.joinable()) loader_.join();  // the previous load has finished
    loading_ = true;
    try {
        loader_ = start_thread_([this, path, done = std::move(done)] {
            Status status = Status::Internal("map load of " + path + " failed unexpectedly");
            RunGuarded("map load", [&] { status = Load(path); });
            if (!status.ok())
                RunGuarded("logging a refused load", [&] {
                    spdlog::warn("map load of {} refused, keeping the old map: {}", path,
                                 status.ToString());
                });
            {
                std::lock_guard<std::mutex> guard(load_mutex_);
                loading_ = false;
            }
            RunGuarded("map load reply", [&] { done(status); });
        });
    } catch (const std::system_error& e) {
        loading_ = false;
        return Status::Internal(std::string("cannot start the map load thread: ") + e.what());
    }
    return Status::Ok();
}

bool MapManager::loading() const {
    std::lock_guard<std::mutex> lock(load_mutex_);
    return loading_;
}

Status MapManager::Save(const std::string& path) const {
    if (loading())
        return Status::Overloaded(
            "a map LOAD is in progress; SAVE would write the map it is "
            "about to replace: retry when the LOAD has replied");
    auto map = Current();
    if (!map) return Status::NoMap("no map is loaded, nothing to save");
    if (Status s = SavePlaceMap(map->info, map->places, path); !s.ok()) return s;
    // The index beside it lets the next LOAD skip the build (no-op for exact search).
    return map->index.Save(IndexPathFor(path));
}

Result<int> MapManager::AddPlace(Place place, const GeometryWindow& window) {
    if (static_cast<int>(place.descriptor.size()) != descriptor_dim_) {
        return Status::BadInput("descriptor has " + std::to_string(place.descriptor.size()) +
                                " values, expected " + std::to_string(descriptor_dim_));
    }
    // Under swap_mutex_: a LOAD swaps under it too, and clears loading_ only after its swap, so
    // a place added here is never overwritten by a LOAD that was running.
    std::lock_guard<std::mutex> lock(swap_mutex_);
    if (loading())
        return Status::Overloaded(
            "a map LOAD is in progress; the place would be lost when the "
            "loaded map replaces this one: retry when the LOAD has replied");
    auto old = Current();
    PlaceMapInfo info;
    PlaceStore places;
    if (old) {
        info = old->info;
        places = old->places;  // shared, not copied
    } else {
        info.descriptor_dim = descriptor_dim_;
        info.model_fingerprint = model_fingerprint_;
        info.created_unix_s = std::chrono::duration_cast<std::chrono::seconds>(
                                  std::chrono::system_clock::now().time_since_epoch())
                                  .count();
    }
    if (!place.geometry.empty()) {
        if (info.geometry_window.rows == 0) info.geometry_window = window;
        // Geometry of another window cannot be decoded with the map's: keep the place without.
        if (info.geometry_window != window) place.geometry.clear();
    }
    places = places.Appended(std::move(place));
    const size_t id = places.size() - 1;
    auto next = std::make_shared<ServedMap>(index_config_);
    if (old && old->index.size() > 0 && old->index.size() == id) {
        // The old index copied (an inverted file shares its cells) and the place added to it:
        // an inverted file files it into its nearest cell instead of training again over a map
        // of a million places.
        Result<PlaceIndex> index = old->index.Copy();
        if (!index.ok())
            return Status::Internal("cannot index the map: " + index.status().message());
        if (Status s = index->Add({places[id].descriptor}); !s.ok())
            return Status::Internal("cannot index the map: " + s.message());
        next->index = std::move(index).value();
    } else {
        std::vector<Descriptor> descriptors;
        descriptors.reserve(places.size());
        for (size_t i = 0; i < places.size(); ++i) descriptors.push_back(places[i].descriptor);
        if (Status s = next->index.Build(descriptors, info.descriptor_dim); !s.ok())
            return Status::Internal("cannot index the map: " + s.message());
    }
    next->info = std::move(info);
    next->places = std::move(places);
    next->path = old ? old->path : std::string();
    Swap(std::move(next));
    return static_cast<int>(id);
}

}  // namespace coral::server
