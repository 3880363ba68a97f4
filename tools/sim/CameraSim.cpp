#include "tools/sim/CameraSim.hpp"

#include <tbb/parallel_for.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

#include "tools/sim/Random.hpp"

namespace coral::sim {
namespace {

using V3 = Eigen::Vector3d;

V3 Lin(double r, double g, double b) {
    return V3(std::pow(r, 2.2), std::pow(g, 2.2), std::pow(b, 2.2));
}

struct Lighting {
    V3 sun_dir = V3::UnitZ();  // towards the sun
    V3 sun = V3::Zero();       // radiance of the directional light
    bool shadows = false;
    V3 sky_zenith, sky_horizon, ambient_sky, ambient_ground, fog_colour;
    double fog_m = 800.0;
    double exposure = 1.0;
    double noise = 0.0;  // sensor noise (1 sigma, display units)
    bool night = false, snow = false;
};

Lighting MakeLighting(const RunCondition& rc, uint64_t seed) {
    Lighting L;
    const double az = ToUnit(Hash(seed, 0x73756eull)) * 2.0 * M_PI;
    auto dir = [az](double elev_deg) {
        const double e = elev_deg * M_PI / 180.0;
        return V3(std::cos(e) * std::cos(az), std::cos(e) * std::sin(az), std::sin(e));
    };
    switch (rc.condition) {
        case Condition::kSun:
            L.sun_dir = dir(42.0);
            L.sun = V3(1.25, 1.15, 1.0);
            L.shadows = true;
            L.sky_zenith = Lin(0.35, 0.55, 0.9);
            L.sky_horizon = Lin(0.75, 0.85, 0.95);
            L.ambient_sky = V3(0.30, 0.34, 0.42);
            L.ambient_ground = V3(0.16, 0.15, 0.13);
            L.fog_colour = Lin(0.78, 0.85, 0.95);
            L.fog_m = 900.0;
            break;
        case Condition::kOvercast:
            L.sky_zenith = Lin(0.72, 0.74, 0.77);
            L.sky_horizon = Lin(0.85, 0.86, 0.87);
            L.ambient_sky = V3(0.95, 0.95, 0.97);
            L.ambient_ground = V3(0.35, 0.35, 0.35);
            L.fog_colour = Lin(0.8, 0.81, 0.82);
            L.fog_m = 500.0;
            break;
        case Condition::kDawn:
            L.sun_dir = dir(7.0);
            L.sun = V3(1.3, 0.62, 0.3);
            L.shadows = true;
            L.sky_zenith = Lin(0.25, 0.3, 0.55);
            L.sky_horizon = Lin(0.95, 0.6, 0.4);
            L.ambient_sky = V3(0.22, 0.2, 0.3);
            L.ambient_ground = V3(0.1, 0.08, 0.08);
            L.fog_colour = Lin(0.8, 0.6, 0.5);
            L.fog_m = 600.0;
            break;
        case Condition::kNight:
            L.night = true;
            L.sky_zenith = Lin(0.01, 0.012, 0.03);
            L.sky_horizon = Lin(0.06, 0.05, 0.07);
            L.ambient_sky = V3(0.012, 0.014, 0.022);
            L.ambient_ground = V3(0.006, 0.006, 0.008);
            L.fog_colour = Lin(0.05, 0.045, 0.05);
            L.fog_m = 300.0;
            L.exposure = 1.1;
            L.noise = 0.015;
            break;
        case Condition::kSnow:
            L.snow = true;
            L.sky_zenith = Lin(0.8, 0.82, 0.85);
            L.sky_horizon = Lin(0.88, 0.89, 0.9);
            L.ambient_sky = V3(0.85, 0.86, 0.9);
            L.ambient_ground = V3(0.5, 0.5, 0.52);
            L.fog_colour = Lin(0.86, 0.87, 0.89);
            L.fog_m = 160.0;
            L.noise = 0.0;
            break;
    }
    return L;
}

// Street lights bucketed on a 20 m grid for the night shading.
class LampGrid {
  public:
    explicit LampGrid(const std::vector<Eigen::Vector3d>& lamps) : lamps_(lamps) {
        for (size_t k = 0; k < lamps.size(); ++k)
            cells_[Key(lamps[k].x(), lamps[k].y())].push_back(static_cast<int>(k));
    }
    template <typename F>
    void ForNear(const V3& p, F&& f) const {
        const int cx = Cell(p.x()), cy = Cell(p.y());
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                auto it = cells_.find(Pack(cx + dx, cy + dy));
                if (it == cells_.end()) continue;
                for (int k : it->second) f(lamps_[k]);
            }
    }

  private:
    static int Cell(double v) { return static_cast<int>(std::floor(v / 20.0)); }
    static int64_t Pack(int x, int y) {  // x in the high half, y in the low (no signed shift)
        return static_cast<int64_t>((uint64_t(uint32_t(x)) << 32) | uint32_t(y));
    }
    static int64_t Key(double x, double y) { return Pack(Cell(x), Cell(y)); }
    const std::vector<Eigen::Vector3d>& lamps_;
    std::unordered_map<int64_t, std::vector<int>> cells_;
};

struct Surface {
    V3 albedo = V3::Constant(0.5);
    V3 emission = V3::Zero();
    double gloss = 0.0;  // sky reflection (glass)
};

V3 ToV3(const Eigen::Vector3f& v) { return v.cast<double>(); }

double Grain(const V3& p, double scale, uint64_t salt) {
    return ToUnit(Hash(static_cast<uint64_t>(std::floor(p.x() * scale) + 1e6),
                       static_cast<uint64_t>(std::floor(p.y() * scale) + 1e6),
                       static_cast<uint64_t>(std::floor(p.z() * scale) + 1e6), salt));
}

Surface GroundSurface(const World& world, const V3& p, const RunCondition& rc, const Lighting& L) {
    Surface s;
    const auto kind = world.GroundAt(p.x(), p.y());
    const double g = Grain(p, 6.0, 17);
    switch (kind) {
        case World::GroundKind::kRoad:
            s.albedo = V3::Constant(0.06 + 0.01 * g);
            break;
        case World::GroundKind::kMarking:
            s.albedo = V3::Constant(0.65);
            break;
        case World::GroundKind::kSidewalk: {
            const bool grout =
                std::fmod(p.x() + 1000.0, 1.5) < 0.06 || std::fmod(p.y() + 1000.0, 1.5) < 0.06;
            s.albedo = V3::Constant(grout ? 0.15 : 0.28 + 0.04 * g);
            break;
        }
        case World::GroundKind::kPaved:
            s.albedo = V3::Constant(0.16 + 0.05 * g);
            break;
        case World::GroundKind::kGrass:
            if (rc.season == Season::kAutumn)
                s.albedo = V3(0.14, 0.12, 0.04) * (0.8 + 0.4 * g);
            else if (rc.season == Season::kWinter)
                s.albedo = V3(0.12, 0.1, 0.06) * (0.8 + 0.4 * g);
            else
                s.albedo = V3(0.06, 0.16, 0.035) * (0.8 + 0.4 * g);
            break;
    }
    if (L.snow) {
        if (kind == World::GroundKind::kRoad || kind == World::GroundKind::kMarking) {
            // Slush with darker tyre tracks.
            const double dx = std::abs(world.town().NearestStreetDx(p.x()));
            const double dy = std::abs(world.town().NearestStreetDy(p.y()));
            const double across = std::min(dx, dy);
            const bool track = std::abs(std::abs(across - 1.75) - 0.8) < 0.3;
            s.albedo = V3::Constant(track ? 0.18 : 0.45 + 0.1 * g);
        } else {
            s.albedo = V3(0.82, 0.84, 0.88) * (0.95 + 0.05 * g);
        }
    }
    return s;
}

Surface ObjectSurface(const World& world, const RayHit& hit, const V3& p, const RunCondition& rc,
                      const Lighting& L, const DynamicScene* dyn) {
    Surface s;
    const Material& m = *hit.material;
    s.albedo = ToV3(m.albedo);
    const bool up = hit.normal.z() > 0.7;
    if (IsDynamicId(hit.object_id)) {
        const DynamicObject* o = dyn ? dyn->Find(hit.object_id) : nullptr;
        if (o && o->cls != ObjectClass::kPedestrian) {
            const V3 q = o->T_world_object.inverse() * p;
            const V3 sz = o->size_m;
            const double body_top = 0.25 + 0.55 * (sz.z() - 0.25);
            if (q.z() > body_top + 0.02 && !up) {
                s.albedo = V3::Constant(0.03);
                s.gloss = 0.25;
            }
            if (L.night && o->cls == ObjectClass::kCar && std::abs(q.y()) > 0.22 * sz.y() &&
                std::abs(q.y()) < 0.47 * sz.y() && q.z() > 0.55 && q.z() < 0.8) {
                if (q.x() > 0.49 * sz.x()) s.emission = V3(6.0, 5.6, 4.8);
                if (q.x() < -0.49 * sz.x()) s.emission = V3(2.5, 0.1, 0.05);
            }
        }
        if (L.snow && up && o && o->cls == ObjectClass::kParkedCar) s.albedo = V3::Constant(0.85);
        return s;
    }
    const SimObject& obj = world.Object(hit.object_id);
    switch (hit.cls) {
        case ObjectClass::kBuilding: {
            if (up) {
                s.albedo = V3::Constant(0.07);
                break;
            }
            const auto& b = obj.box;
            const bool face_x = std::abs(hit.normal.x()) > std::abs(hit.normal.y());
            const double u = face_x ? p.y() - b.min().y() : p.x() - b.min().x();
            const double len = face_x ? b.max().y() - b.min().y() : b.max().x() - b.min().x();
            const double v = p.z() - b.min().z() - 0.3;
            const double fh = m.floor_height_m;
            if (fh <= 0.f || v < 0.0 || u < 0.6 || u > len - 0.6 ||
                v > b.max().z() - b.min().z() - 1.2)
                break;
            const int floor = static_cast<int>(v / fh);
            const double fv = v / fh - floor;
            if (floor == 0 && m.shop_band) {
                if (fv > 0.78) {
                    s.albedo = ToV3(m.trim_albedo);
                    if (L.night) s.emission = ToV3(m.trim_albedo) * 0.8;
                    break;
                }
                if (fv < 0.7 && std::fmod(u, 6.0) > 0.5) {
                    s.albedo = ToV3(m.window_albedo);
                    s.gloss = 0.35;
                    if (L.night) s.emission = V3(0.9, 0.8, 0.6) * 0.6;
                }
                break;
            }
            const double sp = m.window_spacing_m;
            const int col = static_cast<int>((u - 0.6) / sp);
            const double fu = (u - 0.6) / sp - col;
            if (std::abs(fu - 0.5) < 0.5 * m.window_width_frac &&
                std::abs(fv - 0.55) < 0.5 * m.window_height_frac) {
                const double edge = std::min(0.5 * m.window_width_frac - std::abs(fu - 0.5),
                                             0.5 * m.window_height_frac - std::abs(fv - 0.55));
                if (edge * sp < 0.07) {
                    s.albedo = ToV3(m.trim_albedo) * 0.3 + V3::Constant(0.5);  // frame
                } else {
                    s.albedo = ToV3(m.window_albedo);
                    s.gloss = 0.4;
                    const uint64_t h = Hash(hit.object_id, floor, col, face_x ? 1 : 2);
                    if (L.night && ToUnit(h) < 0.3)
                        s.emission = V3(1.0, 0.78, 0.45) * (0.4 + 0.6 * ToUnit(Mix64(h)));
                }
            } else if (std::abs(fv - 0.05) < 0.05) {
                s.albedo *= 0.75;  // floor ledge
            }
            break;
        }
        case ObjectClass::kTreeCrown: {
            const double g = Grain(p, 4.0, 31);
            if (rc.season == Season::kAutumn) {
                const double h = ToUnit(Hash(hit.object_id, 5));
                s.albedo = (h < 0.4    ? V3(0.5, 0.2, 0.03)
                            : h < 0.75 ? V3(0.55, 0.4, 0.05)
                                       : V3(0.4, 0.08, 0.03));
            } else if (rc.season == Season::kWinter) {
                s.albedo = V3(0.09, 0.07, 0.05);
            }
            s.albedo *= 0.7 + 0.6 * g;
            break;
        }
        case ObjectClass::kLamp:
            if (L.night && hit.normal.z() < -0.5) s.emission = V3(9.0, 8.0, 6.0);
            break;
        case ObjectClass::kWall:
            if (obj.material.reflectivity < 0.25f) s.gloss = 0.3;  // glass shelter
            break;
        default:
            break;
    }
    if (L.snow && up) s.albedo = V3(0.85, 0.87, 0.9);
    return s;
}

// y^(1/2.2) for y in 0..1/0.15, interpolated in a table over sqrt(y) (nearly linear there).
struct GammaTable {
    static constexpr int kSize = 4096;
    static constexpr double kMax = 1.0 / 0.15;
    double v[kSize + 1];
    GammaTable() {
        for (int i = 0; i <= kSize; ++i) {
            const double s = static_cast<double>(i) / kSize;
            v[i] = std::pow(kMax * s * s, 1.0 / 2.2);
        }
    }
    double Apply(double y) const {
        const double f = std::sqrt(std::min(y, kMax) / kMax) * kSize;
        const int i = std::min(static_cast<int>(f), kSize - 1);
        return v[i] + (v[i + 1] - v[i]) * (f - i);
    }
};
const GammaTable kGamma;

V3 Sky(const V3& d, const Lighting& L) {
    const double t = std::clamp(d.z(), 0.0, 1.0);
    V3 c = L.sky_horizon * (1 - std::sqrt(t)) + L.sky_zenith * std::sqrt(t);
    if (L.shadows) {
        const double cs = d.dot(L.sun_dir);
        if (cs > 0.9995)
            c = V3::Constant(20.0);
        else if (cs > 0.99)
            c += L.sun * 0.6 * (cs - 0.99) / 0.0095;
    }
    return c;
}

}  // namespace

CameraImage RenderCamera(const World& world, const RunCondition& rc, const DynamicScene* dyn,
                         const Eigen::Isometry3d& T_world_camera, const CameraIntrinsics& in,
                         const CameraNoise& noise) {
    const Lighting L = MakeLighting(rc, world.options().seed);
    const LampGrid lamps(world.town().lamp_lights);
    const int W = in.width, H = in.height;
    CameraImage out;
    cv::Mat radiance(H, W, CV_32FC3);
    out.object_id.create(H, W, CV_32SC1);
    out.depth_m.create(H, W, CV_32FC1);
    const double fx = in.K(0, 0), fy = in.K(1, 1), cx = in.K(0, 2), cy = in.K(1, 2);
    const Eigen::Matrix3d R = T_world_camera.linear();
    const V3 origin = T_world_camera.translation();
    tbb::parallel_for(tbb::blocked_range<int>(0, H, 2), [&](const tbb::blocked_range<int>& rows) {
        std::vector<World::Ray> rays(W), shadow_rays;
        std::vector<RayHit> hits;
        std::vector<uint8_t> occluded;
        std::vector<int> shadow_pixel;
        std::vector<double> shadow_ndl;
        std::vector<V3> albedo(W);
        for (int v = rows.begin(); v != rows.end(); ++v) {
            auto* rad = radiance.ptr<cv::Vec3f>(v);
            auto* ids = out.object_id.ptr<int32_t>(v);
            auto* dep = out.depth_m.ptr<float>(v);
            for (int u = 0; u < W; ++u) {
                const V3 d_cam = V3((u - cx) / fx, (v - cy) / fy, 1.0).normalized();
                rays[u] = {origin, R * d_cam, 0.05, 2000.0};
                dep[u] = static_cast<float>(d_cam.z());  // scaled by t below
            }
            world.IntersectMany(rays, rc.season, dyn, hits, true);
            shadow_rays.clear();
            shadow_pixel.clear();
            shadow_ndl.clear();
            for (int u = 0; u < W; ++u) {
                const V3& d = rays[u].dir;
                const RayHit& hit = hits[u];
                V3 c;
                if (hit.object_id == kNoObject) {
                    c = Sky(d, L);
                    ids[u] = kNoObject;
                    dep[u] = 0.f;
                } else {
                    ids[u] = hit.object_id;
                    dep[u] = static_cast<float>(hit.t * dep[u]);
                    const V3 p = origin + hit.t * d;
                    const V3& n = hit.normal;
                    const Surface s = hit.object_id == kGroundId
                                          ? GroundSurface(world, p, rc, L)
                                          : ObjectSurface(world, hit, p, rc, L, dyn);
                    V3 light =
                        L.ambient_ground + (L.ambient_sky - L.ambient_ground) * (0.5 + 0.5 * n.z());
                    const double ndl = n.dot(L.sun_dir);
                    if (L.shadows && ndl > 0.0) {
                        shadow_rays.push_back({p + n * 0.03, L.sun_dir, 0.0, 800.0});
                        shadow_pixel.push_back(u);
                        shadow_ndl.push_back(ndl);
                    }
                    if (L.night) {
                        lamps.ForNear(p, [&](const Eigen::Vector3d& q) {
                            const V3 l = q - p;
                            const double d2 = l.squaredNorm();
                            const double ndl2 = std::max(0.0, n.dot(l) / std::sqrt(d2));
                            light += V3(1.0, 0.82, 0.55) * (1.6 * ndl2 / (1.0 + d2 / 6.0));
                        });
                    }
                    c = s.albedo.cwiseProduct(light) + s.emission;
                    if (s.gloss > 0) {
                        const V3 r = d - 2.0 * d.dot(n) * n;
                        c = c * (1 - s.gloss) + Sky(r, L) * s.gloss * (L.night ? 0.5 : 0.6);
                    }
                    albedo[u] = s.albedo * (1.0 - s.gloss) * std::exp(-hit.t / L.fog_m);
                    const double f = std::exp(-hit.t / L.fog_m);
                    c = c * f + L.fog_colour * (1 - f);
                }
                rad[u] = cv::Vec3f(float(c.x()), float(c.y()), float(c.z()));
            }
            if (!shadow_rays.empty()) {
                world.OccludedMany(shadow_rays, rc.season, dyn, occluded);
                for (size_t k = 0; k < shadow_rays.size(); ++k) {
                    if (occluded[k]) continue;
                    const int u = shadow_pixel[k];
                    const V3 add = albedo[u].cwiseProduct(L.sun) * shadow_ndl[k];
                    rad[u] += cv::Vec3f(float(add.x()), float(add.y()), float(add.z()));
                }
            }
        }
    });
    if (L.night) {
        // Over-exposure: bright lamps and headlights bloom.
        cv::Mat bright;
        cv::threshold(radiance, bright, 1.0, 0.0, cv::THRESH_TOZERO);
        cv::GaussianBlur(bright, bright, cv::Size(0, 0), std::max(1.5, W / 160.0));
        radiance += bright * 0.6;
    }
    out.bgr.create(H, W, CV_8UC3);
    tbb::parallel_for(tbb::blocked_range<int>(0, H, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v != rows.end(); ++v) {
            const auto* rad = radiance.ptr<cv::Vec3f>(v);
            auto* px = out.bgr.ptr<cv::Vec3b>(v);
            for (int u = 0; u < W; ++u) {
                const uint64_t key = Hash(noise.seed, static_cast<uint64_t>(v) * 65536 + u);
                double rgb[3];
                for (int k = 0; k < 3; ++k) {
                    const double x = std::max(0.0, rad[u][k] * L.exposure);
                    // Soft shoulder before clipping, then display gamma (table lookup).
                    const double y = x / (1.0 + 0.15 * x);
                    rgb[k] = kGamma.Apply(y);
                }
                if (noise.enabled && L.noise > 0.0) {
                    const double lum_noise = L.noise * HashNormal(key);
                    for (int k = 0; k < 3; ++k)
                        rgb[k] += lum_noise + 0.4 * L.noise * HashNormal(Hash(key, k + 1));
                }
                if (noise.enabled && L.snow) {
                    if (ToUnit(Hash(key, 9)) < 0.003)
                        for (double& x : rgb) x = 0.5 * x + 0.5 * 0.95;
                }
                px[u] = cv::Vec3b(cv::saturate_cast<uint8_t>(rgb[2] * 255.0 + 0.5),
                                  cv::saturate_cast<uint8_t>(rgb[1] * 255.0 + 0.5),
                                  cv::saturate_cast<uint8_t>(rgb[0] * 255.0 + 0.5));
            }
        }
    });
    return out;
}

}  // namespace coral::sim
