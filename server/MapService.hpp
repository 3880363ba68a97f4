#pragma once
// Map requests (LOAD, SAVE, ADD_CURRENT, INFO): authorised by a hook, paths checked by the
// MapPathPolicy, served one at a time on their own thread so that recognition never waits on
// them. LOAD replies when the background load has finished (or was refused).
#include <fastrtps/rtps/common/SampleIdentity.h>

#include <functional>
#include <memory>
#include <thread>

#include "common/net/DescriptorModel.hpp"
#include "server/BoundedQueue.hpp"
#include "server/MapManager.hpp"
#include "server/MapPathPolicy.hpp"
#include "server/SessionTable.hpp"

namespace coral::server {

enum class MapOp { kLoad, kSave, kAddCurrent, kInfo };
const char* ToString(MapOp op);  // "load", "save", "add_current", "info"

struct MapJob {
    std::string client_id;
    uint64_t request_id = 0;
    MapOp op = MapOp::kInfo;
    std::string path;
    std::string robot_id;
    std::string peer;  // the requesting DDS writer (GUID), for authorisation and logs
    eprosima::fastrtps::rtps::SampleIdentity identity;
};

struct MapOutcome {
    Status status;
    uint64_t map_version = 0;
    uint32_t num_places = 0;
    std::string map_path;
};

// Decides whether a map request may run. With DDS Security this is where a permissions check
// on the peer's identity goes; the default allows the operations named in the config.
using MapAuthorizer = std::function<Status(const MapJob&)>;
MapAuthorizer AllowOperations(const std::vector<std::string>& operations);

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
