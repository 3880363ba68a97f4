#pragma once
// A map request as the map service and its authorisation hook see it.
#include <fastrtps/rtps/common/SampleIdentity.h>

#include <array>
#include <cstdint>
#include <string>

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
    // The writer's GUID prefix: with DDS Security its first 48 bits derive from the
    // authenticated certificate's subject (MapAuthorizer.hpp).
    std::array<uint8_t, 12> peer_prefix{};
    eprosima::fastrtps::rtps::SampleIdentity identity;
};

}  // namespace coral::server
