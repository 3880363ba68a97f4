#include "tools/sim/World.hpp"

#include <embree3/rtcore.h>

#include <cmath>
#include <stdexcept>

#include "tools/sim/Mesh.hpp"
#include "tools/sim/Random.hpp"

namespace coral::sim {
namespace {

RTCScene CommitScene(RTCDevice device, const std::vector<const Mesh*>& meshes, bool static_scene) {
    RTCScene scene = rtcNewScene(device);
    rtcSetSceneBuildQuality(scene, static_scene ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_LOW);
    for (const Mesh* mesh : meshes) {
        RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        auto* v = static_cast<float*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                    3 * sizeof(float), std::max<size_t>(mesh->vertices.size(), 1)));
        auto* idx = static_cast<unsigned*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                    3 * sizeof(unsigned), mesh->triangles.size()));
        for (size_t k = 0; k < mesh->vertices.size(); ++k)
            for (int c = 0; c < 3; ++c) v[3 * k + c] = mesh->vertices[k][c];
        if (mesh->vertices.empty()) v[0] = v[1] = v[2] = 0.f;
        for (size_t k = 0; k < mesh->triangles.size(); ++k)
            for (int c = 0; c < 3; ++c)
                idx[3 * k + c] = static_cast<unsigned>(mesh->triangles[k][c]);
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene, g);  // ids 0, 1, ... in order
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
    return scene;
}

void AddTreeGeometry(const Tree& tree, bool leafy, Mesh& mesh) {
    const double R = tree.crown_radius_m;
    const Eigen::Vector3d top = tree.base + Eigen::Vector3d(0, 0, tree.trunk_height_m);
    if (leafy) {
        mesh.AddPrism(tree.base, top + Eigen::Vector3d(0, 0, 0.5 * R), tree.trunk_radius_m, 6,
                      tree.trunk_id);
        const Eigen::Vector3d c = top + Eigen::Vector3d(0, 0, 0.85 * R);
        mesh.AddBlob(c, Eigen::Vector3d(R, R, 0.9 * R), tree.shape_seed, 0.22, tree.crown_id);
        if (ToUnit(Hash(tree.shape_seed, 7)) < 0.6) {
            const double a = ToUnit(Hash(tree.shape_seed, 8)) * 2 * M_PI;
            const Eigen::Vector3d off(0.5 * R * std::cos(a), 0.5 * R * std::sin(a), 0.35 * R);
            mesh.AddBlob(c + off, Eigen::Vector3d(0.65 * R, 0.65 * R, 0.6 * R), tree.shape_seed + 1,
                         0.25, tree.crown_id);
        }
        return;
    }
    // Leafless: a taller trunk and a few bare branches.
    const Eigen::Vector3d high = top + Eigen::Vector3d(0, 0, 1.2 * R);
    mesh.AddPrism(tree.base, high, tree.trunk_radius_m, 6, tree.trunk_id);
    const int branches = 5 + static_cast<int>(Hash(tree.shape_seed, 11) % 3);
    for (int b = 0; b < branches; ++b) {
        const double a = (b + ToUnit(Hash(tree.shape_seed, 20 + b))) * 2 * M_PI / branches;
        const double h = top.z() + (0.2 + 0.9 * ToUnit(Hash(tree.shape_seed, 40 + b))) * R;
        const Eigen::Vector3d from(top.x(), top.y(), h);
        const double len = (0.6 + 0.5 * ToUnit(Hash(tree.shape_seed, 60 + b))) * R;
        const Eigen::Vector3d dir = Eigen::Vector3d(std::cos(a), std::sin(a), 0.9).normalized();
        mesh.AddPrism(from, from + len * dir, 0.05 + 0.04 * tree.trunk_radius_m, 4, tree.crown_id);
    }
}

void AddGround(const Town& town, Mesh& mesh) {
    const double cell = 4.0;
    const auto& b = town.bounds;
    const int nx = static_cast<int>(std::ceil((b.max().x() - b.min().x()) / cell));
    const int ny = static_cast<int>(std::ceil((b.max().y() - b.min().y()) / cell));
    const int base = static_cast<int>(mesh.vertices.size());
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            const double x = b.min().x() + i * cell, y = b.min().y() + j * cell;
            mesh.AddVertex({x, y, town.Height(x, y)});
        }
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const int a = base + i + j * (nx + 1);
            mesh.AddQuad(a, a + 1, a + nx + 2, a + nx + 1, kGroundId);
        }
}

void MakeDynamicMesh(const DynamicObject& o, int32_t index, Mesh& mesh) {
    const Eigen::Vector3d s = o.size_m;
    auto box = [](double x0, double y0, double z0, double x1, double y1, double z1) {
        return Eigen::AlignedBox3d(Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1));
    };
    if (o.cls == ObjectClass::kPedestrian) {
        mesh.AddBox(box(-0.5 * s.x(), -0.5 * s.y(), 0.0, 0.5 * s.x(), 0.5 * s.y(), 0.86 * s.z()),
                    o.T_world_object, index);
        mesh.AddBox(box(-0.11, -0.11, 0.86 * s.z(), 0.11, 0.11, s.z()), o.T_world_object, index);
        return;
    }
    const double body_top = 0.25 + 0.55 * (s.z() - 0.25);
    mesh.AddBox(box(-0.5 * s.x(), -0.5 * s.y(), 0.25, 0.5 * s.x(), 0.5 * s.y(), body_top),
                o.T_world_object, index);
    mesh.AddBox(
        box(-0.32 * s.x(), -0.45 * s.y(), body_top - 0.01, 0.2 * s.x(), 0.45 * s.y(), s.z()),
        o.T_world_object, index);
}

void InitRay(RTCRayHit& rh, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0,
             double t1) {
    rh.ray.org_x = static_cast<float>(o.x());
    rh.ray.org_y = static_cast<float>(o.y());
    rh.ray.org_z = static_cast<float>(o.z());
    rh.ray.dir_x = static_cast<float>(d.x());
    rh.ray.dir_y = static_cast<float>(d.y());
    rh.ray.dir_z = static_cast<float>(d.z());
    rh.ray.tnear = static_cast<float>(t0);
    rh.ray.tfar = static_cast<float>(t1);
    rh.ray.time = 0.f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace

std::shared_ptr<const World> World::Build(const WorldOptions& options) {
    std::shared_ptr<World> world(new World());
    world->town_ = BuildTown(options);
    RTCDevice device = rtcNewDevice(nullptr);
    if (!device) throw std::runtime_error("Embree: rtcNewDevice failed");
    world->device_ = device;
    Mesh common;
    AddGround(world->town_, common);
    for (const auto& b : world->town_.boxes) common.AddBox(b.box, b.id);
    for (const auto& g : world->town_.gables) common.AddGable(g.base, g.id);
    for (int leafless = 0; leafless < 2; ++leafless) {
        Mesh trees;
        for (const auto& t : world->town_.trees) AddTreeGeometry(t, leafless == 0, trees);
        world->scenes_[leafless] = CommitScene(device, {&common, &trees}, true);
        world->tri_object_[leafless][0] = common.tri_object;
        world->tri_object_[leafless][1] = trees.tri_object;
    }
    return world;
}

World::~World() {
    for (void* s : scenes_)
        if (s) rtcReleaseScene(static_cast<RTCScene>(s));
    if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

DynamicScene::DynamicScene(const World& world, std::vector<DynamicObject> objects)
    : objects_(std::move(objects)) {
    Mesh mesh;
    for (size_t k = 0; k < objects_.size(); ++k)
        MakeDynamicMesh(objects_[k], static_cast<int32_t>(k), mesh);
    tri_object_ = mesh.tri_object;
    if (!mesh.triangles.empty())
        scene_ = CommitScene(static_cast<RTCDevice>(world.device()), {&mesh}, false);
}

DynamicScene::~DynamicScene() {
    if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

const DynamicObject* DynamicScene::Find(int32_t id) const {
    for (const auto& o : objects_)
        if (o.id == id) return &o;
    return nullptr;
}

bool World::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                      double t_max, Season season, const DynamicScene* dynamics,
                      RayHit& hit) const {
    const int s = season == Season::kWinter ? 1 : 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    InitRay(rh, origin, dir, t_min, t_max);
    rtcIntersect1(static_cast<RTCScene>(scenes_[s]), &ctx, &rh);
    bool found = false;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        found = true;
        hit.object_id = tri_object_[s][rh.hit.geomID][rh.hit.primID];
        const SimObject& o = town_.objects[hit.object_id];
        hit.cls = o.cls;
        hit.material = &o.material;
        hit.t = rh.ray.tfar;
        hit.normal = Eigen::Vector3d(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    }
    if (dynamics && dynamics->scene_) {
        const float tfar = rh.ray.tfar;
        InitRay(rh, origin, dir, t_min, tfar);
        rtcIntersect1(static_cast<RTCScene>(dynamics->scene_), &ctx, &rh);
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
            found = true;
            const DynamicObject& o = dynamics->objects_[dynamics->tri_object_[rh.hit.primID]];
            hit.object_id = o.id;
            hit.cls = o.cls;
            hit.material = &o.material;
            hit.t = rh.ray.tfar;
            hit.normal = Eigen::Vector3d(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
        }
    }
    if (!found) {
        hit = RayHit();
        return false;
    }
    hit.normal.normalize();
    if (hit.normal.dot(dir) > 0) hit.normal = -hit.normal;
    return true;
}

bool World::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                     double t_max, Season season, const DynamicScene* dynamics) const {
    const int s = season == Season::kWinter ? 1 : 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    InitRay(rh, origin, dir, t_min, t_max);
    rtcOccluded1(static_cast<RTCScene>(scenes_[s]), &ctx, &rh.ray);
    if (rh.ray.tfar < 0.f) return true;
    if (dynamics && dynamics->scene_) {
        InitRay(rh, origin, dir, t_min, t_max);
        rtcOccluded1(static_cast<RTCScene>(dynamics->scene_), &ctx, &rh.ray);
        if (rh.ray.tfar < 0.f) return true;
    }
    return false;
}

void World::IntersectMany(const std::vector<Ray>& rays, Season season, const DynamicScene* dynamics,
                          std::vector<RayHit>& hits, bool coherent) const {
    const int s = season == Season::kWinter ? 1 : 0;
    const size_t n = rays.size();
    hits.assign(n, RayHit());
    if (n == 0) return;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags =
        coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    std::vector<RTCRayHit> rh(n);
    for (size_t k = 0; k < n; ++k)
        InitRay(rh[k], rays[k].origin, rays[k].dir, rays[k].t_min, rays[k].t_max);
    rtcIntersect1M(static_cast<RTCScene>(scenes_[s]), &ctx, rh.data(), static_cast<unsigned>(n),
                   sizeof(RTCRayHit));
    for (size_t k = 0; k < n; ++k) {
        if (rh[k].hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        RayHit& h = hits[k];
        h.object_id = tri_object_[s][rh[k].hit.geomID][rh[k].hit.primID];
        const SimObject& o = town_.objects[h.object_id];
        h.cls = o.cls;
        h.material = &o.material;
        h.t = rh[k].ray.tfar;
        h.normal = Eigen::Vector3d(rh[k].hit.Ng_x, rh[k].hit.Ng_y, rh[k].hit.Ng_z);
    }
    if (dynamics && dynamics->scene_) {
        for (size_t k = 0; k < n; ++k) {
            const float tfar = rh[k].ray.tfar;
            InitRay(rh[k], rays[k].origin, rays[k].dir, rays[k].t_min, tfar);
        }
        rtcIntersect1M(static_cast<RTCScene>(dynamics->scene_), &ctx, rh.data(),
                       static_cast<unsigned>(n), sizeof(RTCRayHit));
        for (size_t k = 0; k < n; ++k) {
            if (rh[k].hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
            RayHit& h = hits[k];
            const DynamicObject& o = dynamics->objects_[dynamics->tri_object_[rh[k].hit.primID]];
            h.object_id = o.id;
            h.cls = o.cls;
            h.material = &o.material;
            h.t = rh[k].ray.tfar;
            h.normal = Eigen::Vector3d(rh[k].hit.Ng_x, rh[k].hit.Ng_y, rh[k].hit.Ng_z);
        }
    }
    for (size_t k = 0; k < n; ++k) {
        RayHit& h = hits[k];
        if (h.object_id == kNoObject) continue;
        h.normal.normalize();
        if (h.normal.dot(rays[k].dir) > 0) h.normal = -h.normal;
    }
}

void World::OccludedMany(const std::vector<Ray>& rays, Season season, const DynamicScene* dynamics,
                         std::vector<uint8_t>& occluded) const {
    const int s = season == Season::kWinter ? 1 : 0;
    const size_t n = rays.size();
    occluded.assign(n, 0);
    if (n == 0) return;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    std::vector<RTCRayHit> rh(n);
    std::vector<RTCRay> r(n);
    for (size_t k = 0; k < n; ++k) {
        InitRay(rh[k], rays[k].origin, rays[k].dir, rays[k].t_min, rays[k].t_max);
        r[k] = rh[k].ray;
    }
    rtcOccluded1M(static_cast<RTCScene>(scenes_[s]), &ctx, r.data(), static_cast<unsigned>(n),
                  sizeof(RTCRay));
    for (size_t k = 0; k < n; ++k) occluded[k] = r[k].tfar < 0.f;
    if (dynamics && dynamics->scene_) {
        for (size_t k = 0; k < n; ++k) r[k] = rh[k].ray;
        rtcOccluded1M(static_cast<RTCScene>(dynamics->scene_), &ctx, r.data(),
                      static_cast<unsigned>(n), sizeof(RTCRay));
        for (size_t k = 0; k < n; ++k) occluded[k] |= r[k].tfar < 0.f;
    }
}

World::GroundKind World::GroundAt(double x, double y) const {
    const Town& t = town_;
    const double rh = t.road_half_width_m, sw = t.sidewalk_m;
    const bool in_x = x > t.xs.front() - rh - sw && x < t.xs.back() + rh + sw;
    const bool in_y = y > t.ys.front() - rh - sw && y < t.ys.back() + rh + sw;
    const double dx = t.NearestStreetDx(x), dy = t.NearestStreetDy(y);
    const bool road_v = std::abs(dx) < rh && in_y;  // street along y (line x = const)
    const bool road_h = std::abs(dy) < rh && in_x;
    if (road_v || road_h) {
        auto marking = [](double across, double along, double cross_dist, double rh) {
            if (cross_dist < rh + 0.5) return false;             // inside the intersection
            if (cross_dist < rh + 4.0 && cross_dist > rh + 1.0)  // zebra crossing
                return std::abs(across) < rh - 0.6 && std::fmod(across + 100.0, 1.2) < 0.6;
            if (std::abs(across) < 0.08) return std::fmod(along + 1000.0, 6.0) < 3.0;  // dashed
            return std::abs(std::abs(across) - 3.5) < 0.07;                            // lane edge
        };
        if (road_v && !road_h)
            return marking(dx, y, std::abs(dy), rh) ? GroundKind::kMarking : GroundKind::kRoad;
        if (road_h && !road_v)
            return marking(dy, x, std::abs(dx), rh) ? GroundKind::kMarking : GroundKind::kRoad;
        return GroundKind::kRoad;
    }
    if ((std::abs(dx) < rh + sw && in_y) || (std::abs(dy) < rh + sw && in_x))
        return GroundKind::kSidewalk;
    switch (t.BlockAt(x, y)) {
        case BlockKind::kDense:
        case BlockKind::kIndustrial:
        case BlockKind::kLot:
            return GroundKind::kPaved;
        default:
            return GroundKind::kGrass;
    }
}

}  // namespace coral::sim
