#include "server/MapService.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "common/registration/PlaceGeometry.hpp"
#include "server/Guard.hpp"

namespace coral::server {

const char* ToString(MapOp op) {
    switch (op) {
        case MapOp::kLoad:
            return "load";
        case MapOp::kSave:
            return "save";
        case MapOp::kAddCurrent:
            return "add_current";
        case MapOp::kInfo:
            return "info";
    }
    return "unknown";
}

MapService::MapService(MapManager& maps, SessionTable& sessions,
                       std::shared_ptr<const DescriptorModel> model, MapPathPolicy paths,
                       MapAuthorizer authorize, int capacity, ReplyFn reply)
    : maps_(maps),
      sessions_(sessions),
      model_(std::move(model)),
      paths_(std::move(paths)),
      authorize_(std::move(authorize)),
      reply_(std::move(reply)),
      queue_(static_cast<size_t>(std::max(1, capacity))),
      worker_([this] { Work(); }) {}

MapService::~MapService() { Stop(); }

void MapService::Submit(MapJob job) {
    if (queue_.TryPush(job)) return;
    Answer(job, Info(Status::Overloaded("map request queue is full; retry later")));
}

void MapService::Stop() {
    if (stopped_) return;
    stopped_ = true;
    for (auto& job : queue_.Close()) Answer(job, Info(Status::Internal("server is shutting down")));
    if (worker_.joinable()) worker_.join();
}

MapOutcome MapService::Info(Status status) const {
    MapOutcome out;
    out.status = std::move(status);
    if (auto map = maps_.Current()) {
        out.map_version = map->version;
        out.num_places = static_cast<uint32_t>(map->places.size());
        out.map_path = map->path;
    }
    return out;
}

void MapService::Answer(const MapJob& job, MapOutcome outcome) {
    if (!outcome.status.ok()) {
        spdlog::info("map {} from {} refused: {}", ToString(job.op), job.client_id,
                     outcome.status.ToString());
    }
    reply_(job, outcome);
}

void MapService::Work() {
    for (;;) {
        auto batch = queue_.PopBatch(1);
        if (batch.empty()) return;
        const MapJob& job = batch.front();
        MapOutcome outcome;
        if (!RunGuarded("map request", [&] { outcome = Serve(job); }))
            outcome =
                Info(Status::Internal("unexpected error serving the map request (see the "
                                      "server log); the map is unchanged"));
        // A started LOAD answers from its own thread when done (status OK here means started).
        if (job.op == MapOp::kLoad && outcome.status.ok()) continue;
        RunGuarded("map reply", [&] { Answer(job, std::move(outcome)); });
    }
}

MapOutcome MapService::Serve(const MapJob& job) {
    if (Status allowed = authorize_(job); !allowed.ok()) return Info(allowed);
    switch (job.op) {
        case MapOp::kInfo:
            return Info(Status::Ok());
        case MapOp::kLoad: {
            auto path = paths_.Resolve(job.path, /*for_reading=*/true);
            if (!path.ok()) return Info(path.status());
            spdlog::info("map load of {} requested by {}", *path, job.client_id);
            Status started = maps_.LoadAsync(
                *path, [this, job](const Status& status) { Answer(job, Info(status)); });
            return Info(started);
        }
        case MapOp::kSave: {
            auto path = paths_.Resolve(job.path, /*for_reading=*/false);
            if (!path.ok()) return Info(path.status());
            Status saved = maps_.Save(*path);
            if (saved.ok()) spdlog::info("map saved to {} (version {})", *path, maps_.version());
            MapOutcome out = Info(saved);
            if (saved.ok()) out.map_path = *path;
            return out;
        }
        case MapOp::kAddCurrent: {
            auto session = sessions_.Find(job.robot_id);
            if (!session) {
                if (auto refusal = sessions_.RefusalOf(job.robot_id)) return Info(*refusal);
                return Info(Status::NotReady("no scans from robot '" + job.robot_id + "' yet"));
            }
            auto observation = session->Build();
            if (!observation.ok()) return Info(observation.status());
            auto descriptors = model_->Embed({&observation.value()});
            if (!descriptors.ok())
                return Info(Status::Internal("descriptor computation failed: " +
                                             descriptors.status().message()));
            if (descriptors->size() != 1)
                return Info(Status::Internal("model returned no descriptor"));
            Place place;
            place.descriptor = std::move(descriptors->front());
            place.T_world_lidar = observation->T_world_lidar;
            place.run = job.robot_id;
            place.frame = static_cast<int>(session->stats().scans);
            place.stamp = observation->stamp;
            place.condition = "live";
            // Its geometry, sampled as the map's places are, so later queries can register
            // against it (a place stays usable for retrieval without it).
            GeometrySampling sampling = GeometrySampling::kMean;
            if (auto current = maps_.Current(); current && current->info.geometry_window.rows > 0)
                sampling = current->info.geometry_window.sampling;
            GeometryWindow window;
            if (const ElevationImage* image = ImageForSampling(*observation, sampling)) {
                if (auto geometry = EncodePlaceGeometry(*image); geometry.ok())
                    place.geometry = std::move(geometry).value();
                window = WindowOf(image->config, sampling);
            }
            auto id = maps_.AddPlace(std::move(place), window);
            if (!id.ok()) return Info(id.status());
            spdlog::info("place {} added from robot {} (map version {})", *id, job.robot_id,
                         maps_.version());
            return Info(Status::Ok());
        }
    }
    return Info(Status::BadInput("unknown map operation"));
}

}  // namespace coral::server
