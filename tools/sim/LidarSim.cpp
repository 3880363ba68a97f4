#include "tools/sim/LidarSim.hpp"

#include <tbb/parallel_for.h>

#include <cmath>

#include "tools/sim/Random.hpp"

namespace coral::sim {
namespace {

float GroundReflectivity(World::GroundKind k, Season season) {
    if (season == Season::kWinter) return k == World::GroundKind::kRoad ? 0.25f : 0.7f;
    switch (k) {
        case World::GroundKind::kRoad:
            return 0.12f;
        case World::GroundKind::kMarking:
            return 0.7f;
        case World::GroundKind::kSidewalk:
            return 0.3f;
        case World::GroundKind::kGrass:
            return 0.45f;
        case World::GroundKind::kPaved:
            return 0.25f;
    }
    return 0.2f;
}

}  // namespace

LidarScan RenderLidar(const World& world, Season season, const DynamicScene* dynamics,
                      const Eigen::Isometry3d& T_world_lidar, const LidarModel& model,
                      const LidarNoise& noise) {
    const int beams = model.beams(), steps = model.azimuth_steps;
    struct Slot {
        LidarPoint p;
        int32_t id = kNoObject;
    };
    std::vector<Slot> slots(static_cast<size_t>(beams) * steps);
    std::vector<double> sin_e(beams), cos_e(beams);
    for (int b = 0; b < beams; ++b) {
        const double e = model.elevation_deg[b] * M_PI / 180.0;
        sin_e[b] = std::sin(e);
        cos_e[b] = std::cos(e);
    }
    const Eigen::Matrix3d R = T_world_lidar.linear();
    const Eigen::Vector3d origin = T_world_lidar.translation();
    tbb::parallel_for(
        tbb::blocked_range<int>(0, steps, 8), [&](const tbb::blocked_range<int>& range) {
            std::vector<World::Ray> rays(beams);
            std::vector<RayHit> hits;
            std::vector<Eigen::Vector3d> d_lidar(beams);
            for (int a = range.begin(); a != range.end(); ++a) {
                // Azimuth 0 = forward (+x), counter-clockwise seen from above.
                const double az = 2.0 * M_PI * a / steps;
                const double ca = std::cos(az), sa = std::sin(az);
                for (int b = 0; b < beams; ++b) {
                    d_lidar[b] = Eigen::Vector3d(cos_e[b] * ca, cos_e[b] * sa, sin_e[b]);
                    rays[b] = {origin, R * d_lidar[b], model.min_range_m, model.max_range_m};
                }
                world.IntersectMany(rays, season, dynamics, hits, true);
                for (int b = 0; b < beams; ++b) {
                    const uint64_t key = Hash(noise.seed, static_cast<uint64_t>(a) * 1024 + b);
                    const Eigen::Vector3d& d_world = rays[b].dir;
                    const RayHit& hit = hits[b];
                    Slot& slot = slots[static_cast<size_t>(a) * beams + b];
                    if (noise.enabled && noise.snow_clutter && ToUnit(Hash(key, 91)) < 0.002) {
                        const double r = 1.5 + 12.0 * ToUnit(Hash(key, 92));
                        if (hit.object_id == kNoObject || r < hit.t) {
                            const Eigen::Vector3d p = d_lidar[b] * r;
                            slot.p = {float(p.x()), float(p.y()), float(p.z()), 0.05f};
                            slot.id = kNoObject;
                            continue;
                        }
                    }
                    if (hit.object_id == kNoObject) continue;
                    const double cos_inc = std::abs(hit.normal.dot(d_world));
                    float refl = hit.material ? hit.material->reflectivity : 0.3f;
                    if (hit.object_id == kGroundId) {
                        const Eigen::Vector3d p = origin + hit.t * d_world;
                        refl = GroundReflectivity(world.GroundAt(p.x(), p.y()), season);
                    } else if (season == Season::kWinter && hit.normal.z() > 0.7 &&
                               !IsDynamicId(hit.object_id)) {
                        refl = 0.7f;  // snow on roofs and ledges
                    }
                    double range = hit.t;
                    double intensity =
                        refl * (0.35 + 0.65 * cos_inc) * (1.0 - 0.4 * range / model.max_range_m);
                    if (noise.enabled) {
                        if (ToUnit(Hash(key, 1)) < model.dropout) continue;
                        // Grazing returns and weak far returns get lost.
                        if (cos_inc < 0.08 && ToUnit(Hash(key, 2)) < 0.7) continue;
                        if (intensity * (1.0 - range / model.max_range_m) < 0.01 &&
                            ToUnit(Hash(key, 3)) < 0.5)
                            continue;
                        range += model.range_noise_m * HashNormal(Hash(key, 4));
                        intensity += 0.02 * HashNormal(Hash(key, 5));
                    }
                    const Eigen::Vector3d p = d_lidar[b] * range;
                    slot.p = {float(p.x()), float(p.y()), float(p.z()),
                              static_cast<float>(std::clamp(intensity, 0.0, 1.0))};
                    slot.id = hit.object_id;
                }
            }
        });
    LidarScan scan;
    scan.points.reserve(slots.size() / 2);
    for (int a = 0; a < steps; ++a) {
        for (int b = 0; b < beams; ++b) {
            const Slot& s = slots[static_cast<size_t>(a) * beams + b];
            if (s.p.x == 0.f && s.p.y == 0.f && s.p.z == 0.f) continue;
            scan.points.push_back(s.p);
            scan.object_ids.push_back(s.id);
            scan.beams.push_back(static_cast<uint16_t>(b));
        }
    }
    return scan;
}

}  // namespace coral::sim
