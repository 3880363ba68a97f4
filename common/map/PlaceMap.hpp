#pragma once
// A reference map: places with descriptors and poses, stored in one checksummed file written
// atomically (temp file, fsync, rename) so a crash never damages the previous file.
// File layout: docs/map.md.
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"

namespace coral {

struct Place {
    Descriptor descriptor;
    Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
    std::string run;
    int frame = 0;
    TimestampNs stamp = 0;
    std::string condition;
};

struct PlaceMap {
    int descriptor_dim = 256;
    std::string model_fingerprint;
    int64_t created_unix_s = 0;
    std::vector<Place> places;
};

constexpr uint32_t kPlaceMapFormatVersion = 1;

// Rejects descriptors whose length is not descriptor_dim or that hold NaN/inf.
Status SavePlaceMap(const PlaceMap& map, const std::string& path);
// Validates size, magic, version, checksum and dimension; the message names what is wrong.
Result<PlaceMap> LoadPlaceMap(const std::string& path);
// As above, and the map's descriptor dimension must equal expected_dim (the model's).
Result<PlaceMap> LoadPlaceMap(const std::string& path, int expected_dim);

}  // namespace coral
