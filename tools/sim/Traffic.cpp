#include "tools/sim/Traffic.hpp"

#include <cmath>

#include "tools/sim/Random.hpp"

namespace coral::sim {
namespace {

Eigen::Vector3f CarColour(uint64_t h) {
    static const Eigen::Vector3f colours[] = {
        {0.8f, 0.8f, 0.8f},   {0.02f, 0.02f, 0.02f}, {0.35f, 0.35f, 0.38f},
        {0.6f, 0.05f, 0.04f}, {0.05f, 0.12f, 0.4f},  {0.55f, 0.55f, 0.6f},
        {0.9f, 0.9f, 0.88f},  {0.1f, 0.25f, 0.12f},  {0.7f, 0.5f, 0.1f}};
    return colours[h % (sizeof(colours) / sizeof(colours[0]))];
}

Eigen::Isometry3d Place(const Town& town, double x, double y, double heading) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, town.Height(x, y));
    return T;
}

}  // namespace

Traffic::Traffic(const Town& town, const TrafficOptions& o, int run_index) : town_(town) {
    const uint64_t seed = town.options.seed;
    int32_t next_id = kFirstDynamicId;
    // Parked cars: half the slots have a resident car (same in every run), the others are
    // occupied per run.
    for (size_t k = 0; k < town.parking.size(); ++k) {
        const auto& slot = town.parking[k];
        const bool resident = ToUnit(Hash(seed, 0x70726bull, k)) < 0.5;
        const double p = resident ? 1.0 : std::max(0.0, (o.parked_fraction - 0.5) / 0.5);
        const uint64_t h =
            resident ? Hash(seed, 0x636f6cull, k) : Hash(seed, 0x726e6bull, k, run_index);
        const int32_t id = next_id++;
        if (ToUnit(Hash(h, 1)) >= p) continue;
        Agent a;
        a.object.id = id;
        a.object.cls = ObjectClass::kParkedCar;
        a.object.size_m =
            Eigen::Vector3d(3.9 + 0.9 * ToUnit(Hash(h, 2)), 1.75 + 0.15 * ToUnit(Hash(h, 3)),
                            1.4 + 0.4 * ToUnit(Hash(h, 4)));
        a.object.material.albedo = CarColour(Hash(h, 5));
        a.object.material.reflectivity = 0.6f;
        a.object.T_world_object = Place(town, slot.xy.x(), slot.xy.y(), slot.heading_rad);
        agents_.push_back(a);
    }
    // Moving cars and pedestrians along the grid streets.
    Rng r(Hash(seed, 0x747266ull, static_cast<uint64_t>(run_index)));
    double street_len = 0.0;
    street_len += (town.xs.size()) * (town.ys.back() - town.ys.front());
    street_len += (town.ys.size()) * (town.xs.back() - town.xs.front());
    const int cars = static_cast<int>(o.density * street_len / 90.0);
    const int walkers = static_cast<int>(o.density * street_len / 70.0);
    for (int k = 0; k < cars + walkers; ++k) {
        Agent a;
        const bool car = k < cars;
        a.moving = true;
        a.orient = r.Int(0, 1);
        const auto& lines = a.orient == 0 ? town.xs : town.ys;
        const auto& cross = a.orient == 0 ? town.ys : town.xs;
        a.dir = r.Chance(0.5) ? 1 : -1;
        const double line = lines[r.Next() % lines.size()];
        // Right-hand traffic: driving +along on the right means offset to -x for streets along y.
        const double right = a.orient == 0 ? 1.0 : -1.0;
        const double lateral = car ? 1.75 : town.road_half_width_m + r.Uniform(0.8, 2.4);
        const double side = car ? 1.0 : (r.Chance(0.5) ? 1.0 : -1.0);
        a.coord = line + right * a.dir * lateral * side;
        a.from = cross.front();
        a.to = cross.back();
        a.s0 = r.Uniform(0.0, a.to - a.from);
        a.speed = car ? r.Uniform(5.0, 12.0) : r.Uniform(0.9, 1.6);
        a.object.id = next_id++;
        a.object.cls = car ? ObjectClass::kCar : ObjectClass::kPedestrian;
        const uint64_t h = r.Next();
        if (car) {
            a.object.size_m =
                Eigen::Vector3d(3.9 + 1.0 * ToUnit(Hash(h, 2)), 1.75 + 0.2 * ToUnit(Hash(h, 3)),
                                1.4 + 0.5 * ToUnit(Hash(h, 4)));
            a.object.material.albedo = CarColour(Hash(h, 5));
            a.object.material.reflectivity = 0.6f;
        } else {
            a.object.size_m = Eigen::Vector3d(0.35, 0.5, 1.55 + 0.35 * ToUnit(Hash(h, 2)));
            const float c = 0.1f + 0.5f * static_cast<float>(ToUnit(Hash(h, 3)));
            a.object.material.albedo =
                Eigen::Vector3f(c, c * 0.9f, c * (0.7f + 0.6f * float(ToUnit(Hash(h, 4)))));
            a.object.material.reflectivity = 0.35f;
        }
        agents_.push_back(a);
    }
}

std::vector<DynamicObject> Traffic::At(double t, const Eigen::Vector2d& ego, double keep_out,
                                       double max_distance) const {
    std::vector<DynamicObject> out;
    for (const auto& a : agents_) {
        DynamicObject o = a.object;
        if (a.moving) {
            const double len = a.to - a.from;
            double s = std::fmod(a.s0 + a.dir * a.speed * t, len);
            if (s < 0) s += len;
            const double along = a.from + s;
            const double x = a.orient == 0 ? a.coord : along, y = a.orient == 0 ? along : a.coord;
            const double heading =
                a.orient == 0 ? (a.dir > 0 ? M_PI / 2 : -M_PI / 2) : (a.dir > 0 ? 0.0 : M_PI);
            o.T_world_object = Place(town_, x, y, heading);
        }
        const Eigen::Vector2d p = o.T_world_object.translation().head<2>();
        const double d = (p - ego).norm();
        if (d < keep_out || d > max_distance) continue;
        out.push_back(std::move(o));
    }
    return out;
}

}  // namespace coral::sim
