#pragma once
// The procedural town (pure data, no ray tracing): a street grid with blocks of varied size, a
// closed route along the boundary of a random group of blocks (so it turns at intersections and
// returns to its start), buildings, trees, poles, lamps, signs and parking slots, on gently
// sloped terrain. Everything is a function of WorldOptions (seeded, deterministic).
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "tools/sim/SimTypes.hpp"

namespace coral::sim {

struct WorldOptions {
    uint64_t seed = 1;
    double route_length_m = 600.0;     // target length of the closed route
    double terrain_amplitude_m = 2.5;  // peak height of the gentle hills
    double lookalike_fraction = 0.15;  // blocks copied from a few templates (perceptual aliasing)
    double open_fraction = 0.12;       // parks, lots, fields: little structure
    int margin_blocks = 2;             // built-up blocks around the route
};

// One static object (its triangles carry its id).
struct SimObject {
    int32_t id = kNoObject;
    ObjectClass cls = ObjectClass::kNone;
    Material material;
    Eigen::AlignedBox3d box;  // bounds (facade coordinates for buildings)
};

enum class BlockKind : uint8_t { kDense, kHouses, kIndustrial, kPark, kLot, kField };

struct Tree {
    int32_t trunk_id = 0, crown_id = 0;
    Eigen::Vector3d base;  // on the ground
    double trunk_height_m = 2.5, trunk_radius_m = 0.2, crown_radius_m = 2.5;
    uint64_t shape_seed = 0;
};

struct ParkingSlot {
    Eigen::Vector2d xy;
    double heading_rad = 0.0;
};

struct Town {
    WorldOptions options;
    double road_half_width_m = 5.5;  // lane 3.5 m + parking strip 2 m each side
    double sidewalk_m = 3.0;
    std::vector<double> xs, ys;          // street centre lines (grid)
    std::vector<BlockKind> blocks;       // (xs.size()-1) x (ys.size()-1), index i + j * nx
    std::vector<Eigen::Vector2d> route;  // closed loop corners, counter-clockwise
    // The inner region of the grid (the loop lies in it; built-up margin blocks around it):
    // cells inner_first .. inner_first + inner_cells - 1 on both axes. Tours drive its streets.
    int inner_first = 0, inner_cells = 0;
    std::vector<SimObject> objects;  // index = id (0 and 1 are placeholders)
    // Boxes of the static solids (id, box): buildings, roof structures, walls, props.
    struct BoxPart {
        int32_t id;
        Eigen::AlignedBox3d box;
    };
    std::vector<BoxPart> boxes;
    struct GablePart {  // pitched roof on top of a box (ridge along the longer side)
        int32_t id;
        Eigen::AlignedBox3d base;  // the roof's footprint at eave height, max.z = ridge
    };
    std::vector<GablePart> gables;
    std::vector<Tree> trees;
    std::vector<Eigen::Vector3d> lamp_lights;  // street light positions
    std::vector<ParkingSlot> parking;
    Eigen::AlignedBox2d bounds;  // ground extent

    double Height(double x, double y) const;  // terrain height [m]
    Eigen::Vector2d Gradient(double x, double y) const;
    BlockKind BlockAt(double x, double y) const;  // kField outside the grid
    // Signed distance to the nearest street centre line along x and y.
    double NearestStreetDx(double x) const;
    double NearestStreetDy(double y) const;
    double RouteLength() const;
    int32_t AddObject(ObjectClass cls, const Material& m, const Eigen::AlignedBox3d& box);
};

Town BuildTown(const WorldOptions& options);

}  // namespace coral::sim
