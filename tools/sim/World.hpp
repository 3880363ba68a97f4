#pragma once
// The ray-traceable world: the town's static geometry in Embree scenes (one per tree foliage
// state) plus, per frame, a small scene of dynamic objects (parked and moving cars,
// pedestrians). Thread-safe for concurrent queries once built.
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "common/core/Status.hpp"
#include "tools/sim/SimTypes.hpp"
#include "tools/sim/Town.hpp"

namespace coral::sim {

// A dynamic object at one instant. Its frame: origin on the ground at the footprint centre,
// x forward, y left, z up.
struct DynamicObject {
    int32_t id = kFirstDynamicId;         // >= kFirstDynamicId
    ObjectClass cls = ObjectClass::kCar;  // kCar, kParkedCar or kPedestrian
    Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
    Eigen::Vector3d size_m = Eigen::Vector3d(4.3, 1.8, 1.5);  // length, width, height
    Material material;
};

struct RayHit {
    double t = 0.0;                 // distance along the unit direction [m]
    int32_t object_id = kNoObject;  // kNoObject = nothing hit
    ObjectClass cls = ObjectClass::kNone;
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, facing the ray origin
    const Material* material = nullptr;
};

class World;

// Per-frame geometry of dynamic objects (build once per frame, query from any thread).
class DynamicScene {
  public:
    DynamicScene(const World& world, std::vector<DynamicObject> objects);
    ~DynamicScene();
    DynamicScene(const DynamicScene&) = delete;
    DynamicScene& operator=(const DynamicScene&) = delete;
    const std::vector<DynamicObject>& objects() const { return objects_; }
    const DynamicObject* Find(int32_t id) const;

  private:
    friend class World;
    std::vector<DynamicObject> objects_;
    std::vector<int32_t> tri_object_;  // triangle -> index into objects_
    void* scene_ = nullptr;            // RTCScene
};

class World {
  public:
    static std::shared_ptr<const World> Build(const WorldOptions& options);
    ~World();
    World(const World&) = delete;
    World& operator=(const World&) = delete;

    const Town& town() const { return town_; }
    const WorldOptions& options() const { return town_.options; }
    // Static object by id (ids 0 and 1 are "nothing" and the terrain).
    const SimObject& Object(int32_t id) const { return town_.objects.at(id); }

    // Nearest surface along origin + t * dir (dir unit), t in (t_min, t_max).
    bool Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max, Season season, const DynamicScene* dynamics, RayHit& hit) const;
    bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                  double t_max, Season season, const DynamicScene* dynamics) const;

    // Batched queries (Embree ray streams; faster for coherent rays such as an image row).
    struct Ray {
        Eigen::Vector3d origin;
        Eigen::Vector3d dir;  // unit
        double t_min = 0.0, t_max = 1e4;
    };
    // hits[k].object_id == kNoObject where ray k hit nothing.
    void IntersectMany(const std::vector<Ray>& rays, Season season, const DynamicScene* dynamics,
                       std::vector<RayHit>& hits, bool coherent) const;
    void OccludedMany(const std::vector<Ray>& rays, Season season, const DynamicScene* dynamics,
                      std::vector<uint8_t>& occluded) const;

    // Terrain appearance at a ground point: albedo (linear RGB) and LiDAR reflectivity.
    enum class GroundKind : uint8_t { kRoad, kMarking, kSidewalk, kGrass, kPaved };
    GroundKind GroundAt(double x, double y) const;

    void* device() const { return device_; }  // RTCDevice

  private:
    World() = default;
    Town town_;
    void* device_ = nullptr;                 // RTCDevice
    void* scenes_[2] = {nullptr, nullptr};   // leafy, leafless (RTCScene)
    std::vector<int32_t> tri_object_[2][2];  // [scene][geometry] triangle -> object id
};

}  // namespace coral::sim
