#pragma once
// Map requests (LOAD, SAVE, ADD_CURRENT, INFO): authorised by a hook, paths checked by the
// MapPathPolicy, served one at a time on their own thread so that recognition never waits on
// them. LOAD replies when the background load has finished (or was refused).
#include <functional>
#include <memory>
#include <thread>

#include "common/net/DescriptorModel.hpp"
#include "server/BoundedQueue.hpp"
#include "server/MapAuthorizer.hpp"
#include "server/MapJob.hpp"
#include "server/MapManager.hpp"
#include "server/MapPathPolicy.hpp"
#include "server/SessionTable.hpp"

namespace coral::server {

struct MapOutcome {
    Status status;
    uint64_t map_version = 0;
    uint32_t num_places = 0;
    std::string map_path;
};

class MapService {
  public:
    using ReplyFn = std::function<void(const MapJob&, const MapOutcome&)>;
    MapService(MapManager& maps, SessionTable& sessions,
               std::shared_ptr<const DescriptorModel> model, MapPathPolicy paths,
               MapAuthorizer authorize, int capacity, ReplyFn reply);
    ~MapService();

    // Queues the request, or answers OVERLOADED at once when the queue is full.
    void Submit(MapJob job);
    void Stop();  // queued requests are answered INTERNAL

  private:
    void Work();
    MapOutcome Serve(const MapJob& job);
    MapOutcome Info(Status status) const;
    void Answer(const MapJob& job, MapOutcome outcome);

    MapManager& maps_;
    SessionTable& sessions_;
    std::shared_ptr<const DescriptorModel> model_;
    MapPathPolicy paths_;
    MapAuthorizer authorize_;
    ReplyFn reply_;
    BoundedQueue<MapJob> queue_;
    std::thread worker_;
    bool stopped_ = false;
};

}  // namespace coral::server
