#pragma once
// A reference map: places with descriptors and poses, stored in one checksummed file written
// atomically (temp file, fsync, rename) so a crash never damages the previous file.
// File layout: docs/map.md.
#include <cstddef>
#include <cstdint>
#include <functional>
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
    // Local geometry for registration (format 2): the place's elevation image in the map's
    // geometry window, encoded by common/registration/PlaceGeometry (PNG of the grey image).
    // Empty: none (maps of format 1, or places added without it).
    std::vector<uint8_t> geometry;
};

// The elevation window every place's geometry was cut in (rows 0: the map stores none).
// How a place's geometry image samples the elevation map (common/elevation BuildGeometryImage):
// the highest map cell under each window cell (format 2 maps, the network's input) or the mean
// (format 3 on, finer relative poses). A query is registered with an image sampled the same way.
enum class GeometrySampling : uint8_t { kHighest = 0, kMean = 1 };

struct GeometryWindow {
    int rows = 0;
    int cols = 0;
    double cell_size_m = 0.0;
    bool forward = false;
    double min_height_m = 0.0;  // grey 1 and 255 (ElevationImageConfig)
    double max_height_m = 0.0;
    GeometrySampling sampling = GeometrySampling::kMean;

    bool operator==(const GeometryWindow& o) const {
        return rows == o.rows && cols == o.cols && cell_size_m == o.cell_size_m &&
               forward == o.forward && min_height_m == o.min_height_m &&
               max_height_m == o.max_height_m && sampling == o.sampling;
    }
    bool operator!=(const GeometryWindow& o) const { return !(*this == o); }
};

// What a map says about all its places (the file's header).
struct PlaceMapInfo {
    int descriptor_dim = 256;
    std::string model_fingerprint;
    int64_t created_unix_s = 0;
    GeometryWindow geometry_window;
    // The format version the map was read from (SavePlaceMap always writes the current one).
    uint32_t format_version = 3;
};

struct PlaceMap : PlaceMapInfo {
    std::vector<Place> places;
};

// 2: adds the geometry window and each place's geometry; 3: the geometry's sampling. Versions 1
// and 2 still load (2 with GeometrySampling::kHighest).
constexpr uint32_t kPlaceMapFormatVersion = 3;
// Largest encoded geometry of one place (an 80 x 80 window takes a few KB).
constexpr uint32_t kMaxPlaceGeometryBytes = 1u << 20;
// Default cap on the size of a map (and index) file the loaders accept. A loader holds the whole
// file in memory, so a cap must stay below the memory the process may use: it is what stops a
// file with a valid header and an absurd size (e.g. sparse) from exhausting memory.
constexpr uint64_t kDefaultMaxMapBytes = 16ull << 30;
// How far R^T R may be from I (and det R from +1), per element, for a pose to count as rigid.
constexpr double kPoseOrthonormalTolerance = 1e-6;

// What both SavePlaceMap and LoadPlaceMap require of place `index`: a descriptor of dim finite
// values, geometry of at most kMaxPlaceGeometryBytes, and a finite rigid pose (rotation orthonormal
// with det +1 within kPoseOrthonormalTolerance, bottom row 0 0 0 1). The message names the place
// and the problem.
Status ValidatePlace(const Place& p, int dim, size_t index);

// Rejects places that fail ValidatePlace and names that are too long; the old file is untouched.
Status SavePlaceMap(const PlaceMap& map, const std::string& path);
// The same for `count` places that place_at(0 .. count-1) returns, wherever they are kept
// (common/map/PlaceStore.hpp).
using PlaceAt = std::function<const Place&(size_t)>;
Status SavePlaceMap(const PlaceMapInfo& info, size_t count, const PlaceAt& place_at,
                    const std::string& path);
// Validates size (at most kDefaultMaxMapBytes), magic, version, checksum, dimension and every
// place (ValidatePlace); the message names what is wrong.
Result<PlaceMap> LoadPlaceMap(const std::string& path);
// As above, and the map's descriptor dimension must equal expected_dim (the model's; 0: any).
Result<PlaceMap> LoadPlaceMap(const std::string& path, int expected_dim);
// As above with a cap on the file size: a larger file is refused, naming its size and the cap,
// after only its fixed-size header has been read.
Result<PlaceMap> LoadPlaceMap(const std::string& path, int expected_dim, uint64_t max_bytes);

}  // namespace coral
