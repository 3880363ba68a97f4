#include "server/MapManager.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

namespace coral::server {

MapManager::MapManager(const IndexConfig& index, std::string model_fingerprint, int descriptor_dim)
    : index_config_(index),
      model_fingerprint_(std::move(model_fingerprint)),
      descriptor_dim_(descriptor_dim) {}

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
        // A FLANN index saved beside the map file (by build-map or SAVE) is reused when it
        // matches; otherwise it is built here, off the serving path.
        Result<PlaceIndex> index = path.empty() ? Result<PlaceIndex>(PlaceIndex(index_config_))
                                                : LoadOrBuildIndex(map, path, index_config_, false);
        if (!index.ok())
            return Status::Internal("cannot index map " + path + ": " + index.status().message());
        next->index = std::move(index).value();
        if (path.empty()) {
            Status built = next->index.Build(map);
            if (!built.ok()) return Status::Internal("cannot index the map: " + built.message());
        }
    }
    next->map = std::move(map);
    return next;
}

void MapManager::Swap(std::shared_ptr<ServedMap> next) {
    next->version = ++last_version_;
    std::atomic_store(&current_, std::shared_ptr<const ServedMap>(std::move(next)));
}

Status MapManager::Load(const std::string& path) {
    const auto start = std::chrono::steady_clock::now();
    Result<PlaceMap> map = LoadPlaceMap(path);
    if (!map.ok()) return map.status();
    auto prepared = Prepare(std::move(map).value(), path);
    if (!prepared.ok()) return prepared.status();
    std::lock_guard<std::mutex> lock(swap_mutex_);
    const size_t places = (*prepared)->map.places.size();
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
    loader_ = std::thread([this, path, done = std::move(done)] {
        Status status = Load(path);
        if (!status.ok())
            spdlog::warn("map load of {} refused, keeping the old map: {}", path,
                         status.ToString());
        {
            std::lock_guard<std::mutex> guard(load_mutex_);
            loading_ = false;
        }
        done(status);
    });
    return Status::Ok();
}

bool MapManager::loading() const {
    std::lock_guard<std::mutex> lock(load_mutex_);
    return loading_;
}

Status MapManager::Save(const std::string& path) const {
    auto map = Current();
    if (!map) return Status::NoMap("no map is loaded, nothing to save");
    if (Status s = SavePlaceMap(map->map, path); !s.ok()) return s;
    // The index beside it lets the next LOAD skip the build (no-op for exact search).
    return map->index.Save(IndexPathFor(path));
}

Result<int> MapManager::AddPlace(Place place) {
    if (static_cast<int>(place.descriptor.size()) != descriptor_dim_) {
        return Status::BadInput("descriptor has " + std::to_string(place.descriptor.size()) +
                                " values, expected " + std::to_string(descriptor_dim_));
    }
    std::lock_guard<std::mutex> lock(swap_mutex_);
    auto old = Current();
    PlaceMap map;
    if (old) {
        map = old->map;
    } else {
        map.descriptor_dim = descriptor_dim_;
        map.model_fingerprint = model_fingerprint_;
        map.created_unix_s = std::chrono::duration_cast<std::chrono::seconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
    }
    map.places.push_back(std::move(place));
    const int id = static_cast<int>(map.places.size()) - 1;
    auto prepared = Prepare(std::move(map), "");  // index built in memory
    if (!prepared.ok()) return prepared.status();
    (*prepared)->path = old ? old->path : std::string();
    Swap(std::move(prepared).value());
    return id;
}

}  // namespace coral::server
