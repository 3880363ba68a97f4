#include "tools/coral/SimArgs.hpp"

#include <sstream>

namespace coral::tools {

void AddSimOptions(CLI::App* sub, SimArgs& a) {
    sub->add_option("--seed", a.seed, "World seed (same seed = same town and route)")
        ->capture_default_str();
    sub->add_option("--conditions", a.conditions,
                    "Comma-separated runs: sun, overcast, dawn, night, snow, optionally with a "
                    "season (overcast-winter, sun-autumn)")
        ->capture_default_str();
    sub->add_option("--frames", a.frames, "Frames per run [default: 300]")
        ->check(CLI::Range(1, 100000));
    sub->add_option("--lidar", a.lidar, "LiDAR model: hdl64, vlp32 or vlp16 [default: hdl64]");
    sub->add_option("--azimuth-steps", a.azimuth_steps,
                    "LiDAR firings per revolution (0 = model default)")
        ->check(CLI::Range(0, 10000));
    sub->add_option("--camera", a.camera, "Camera image size WIDTHxHEIGHT [default: 640x480]");
    sub->add_option("--camera-hfov", a.hfov_deg, "Camera horizontal field of view [deg]")
        ->capture_default_str();
    sub->add_flag("--reverse", a.reverse, "Every second run drives the route backwards");
    sub->add_option("--route", a.route,
                    "loop: laps of a closed loop round a group of blocks; tour: one long drive "
                    "through the town's inner streets that passes them several times in both "
                    "directions (like KITTI 08) [default: loop]");
    sub->add_option("--traffic", a.traffic, "Traffic density (0 = none, 1 = normal)")
        ->capture_default_str();
    sub->add_option("--spacing", a.spacing_m, "Mean distance between frames [m]")
        ->capture_default_str();
    sub->add_option("--odom-drift", a.odom_drift,
                    "Odometry drift level (0 = exact; 0.01: end-point error about 0.1-0.6 % of "
                    "the distance travelled)")
        ->capture_default_str();
    sub->add_option("--route-length", a.route_length_m,
                    "Longest loop [m] (0 = 0.8 x frames x spacing, so runs close the loop and "
                    "revisit their start; with --route tour 0.12 x, which sizes the town the "
                    "tour drives through)");
    sub->add_flag("--small", a.small,
                  "Tiny test preset (vlp16 with 360 steps, 160x120, 6 frames, 250 m route); "
                  "explicit options still apply");
}

Result<sim::SimOptions> ToSimOptions(const SimArgs& a) {
    sim::SimOptions o = a.small ? sim::SmallTestOptions() : sim::DefaultSimOptions();
    o.world.seed = a.seed;
    o.conditions.clear();
    std::stringstream ss(a.conditions);
    for (std::string item; std::getline(ss, item, ',');) {
        if (item.empty()) continue;
        auto c = sim::ParseCondition(item);
        if (!c.ok()) return c.status();
        o.conditions.push_back(*c);
    }
    if (!a.lidar.empty()) {
        auto lidar = sim::LidarPreset(a.lidar);
        if (!lidar.ok()) return lidar.status();
        o.rig.lidar = *lidar;
    }
    if (a.azimuth_steps > 0) o.rig.lidar.azimuth_steps = a.azimuth_steps;
    if (!a.camera.empty()) {
        auto cam = sim::ParseCameraSize(a.camera);
        if (!cam.ok()) return cam.status();
        o.rig.camera.width = cam->width;
        o.rig.camera.height = cam->height;
    }
    if (!(a.hfov_deg > 10.0 && a.hfov_deg < 150.0))
        return Status::BadInput("--camera-hfov must be in 10..150 deg");
    o.rig.camera.hfov_deg = a.hfov_deg;
    if (a.frames > 0) o.trajectory.frames = a.frames;
    o.trajectory.frame_spacing_m = a.spacing_m;
    o.trajectory.odom_drift = a.odom_drift;
    o.traffic.density = a.traffic;
    o.reverse = a.reverse;
    if (a.route == "tour")
        o.trajectory.route_mode = sim::RouteMode::kTour;
    else if (a.route != "loop")
        return Status::BadInput("--route must be loop or tour, not '" + a.route + "'");
    if (a.route_length_m < 0.0)
        return Status::BadInput("--route-length must be >= 0 (0 = automatic)");
    if (a.route_length_m > 0.0)
        o.world.route_length_m = a.route_length_m;
    else if (!a.small)
        o.world.route_length_m = 0.0;
    return o;
}

}  // namespace coral::tools
