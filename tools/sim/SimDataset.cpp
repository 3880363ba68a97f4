#include "tools/sim/SimDataset.hpp"

#include <tbb/parallel_for.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/dataset/KittiFiles.hpp"
#include "tools/sim/SimScene.hpp"

namespace coral::sim {
namespace {

namespace fs = std::filesystem;

nlohmann::json MatrixJson(const Eigen::Matrix4d& M) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
    return rows;
}

nlohmann::json DescribeDataset(const SimOptions& o, const Town& town) {
    nlohmann::json j;
    j["format"] = "coral-sim";
    j["format_version"] = 1;
    j["seed"] = o.world.seed;
    const CameraIntrinsics in = o.rig.camera.Intrinsics();
    j["generator"] = {{"frames", o.trajectory.frames},
                      {"frame_spacing_m", o.trajectory.frame_spacing_m},
                      {"cruise_speed_mps", o.trajectory.cruise_speed_mps},
                      {"reverse", o.reverse},
                      {"traffic_density", o.traffic.density},
                      {"odom_drift", o.trajectory.odom_drift},
                      {"route_length_m", town.RouteLength()},
                      {"route_mode", ToString(o.trajectory.route_mode)},
                      {"terrain_amplitude_m", o.world.terrain_amplitude_m},
                      {"lookalike_fraction", o.world.lookalike_fraction},
                      {"open_fraction", o.world.open_fraction}};
    const LidarModel& l = o.rig.lidar;
    j["sensors"]["lidar"] = {{"model", l.name},
                             {"beams", l.beams()},
                             {"elevation_deg", l.elevation_deg},
                             {"azimuth_steps", l.azimuth_steps},
                             {"min_range_m", l.min_range_m},
                             {"max_range_m", l.max_range_m},
                             {"range_noise_m", l.range_noise_m},
                             {"dropout", l.dropout},
                             {"mount_height_m", l.mount_height_m}};
    j["sensors"]["camera"] = {
        {"width", in.width}, {"height", in.height}, {"hfov_deg", o.rig.camera.hfov_deg},
        {"fx", in.K(0, 0)},  {"fy", in.K(1, 1)},    {"cx", in.K(0, 2)},
        {"cy", in.K(1, 2)}};
    j["sensors"]["T_lidar_camera"] = MatrixJson(o.rig.T_lidar_camera().matrix());
    j["sensors"]["T_cam0_lidar"] = MatrixJson(o.rig.T_cam0_lidar().matrix());
    j["runs"] = nlohmann::json::array();
    for (size_t r = 0; r < o.conditions.size(); ++r) {
        const bool rev = o.reverse && r % 2 == 1;
        j["runs"].push_back({{"name", RunName(static_cast<int>(r))},
                             {"condition", ToString(o.conditions[r].condition)},
                             {"season", ToString(o.conditions[r].season)},
                             {"direction", rev ? "reverse" : "forward"},
                             {"num_frames", o.trajectory.frames}});
    }
    return j;
}

}  // namespace

SimOptions DefaultSimOptions() {
    SimOptions o;
    o.rig.lidar = LidarPreset("hdl64").value();
    for (const char* c : {"overcast", "night", "snow"})
        o.conditions.push_back(ParseCondition(c).value());
    return o;
}

SimOptions SmallTestOptions() {
    SimOptions o;
    o.rig.lidar = LidarPreset("vlp16").value();
    o.rig.lidar.azimuth_steps = 360;
    o.rig.camera.width = 160;
    o.rig.camera.height = 120;
    o.trajectory.frames = 6;
    o.world.route_length_m = 250.0;
    o.world.margin_blocks = 1;
    for (const char* c : {"overcast", "night"}) o.conditions.push_back(ParseCondition(c).value());
    return o;
}

double EffectiveRouteLength(const SimOptions& o) {
    if (o.world.route_length_m > 0.0) return o.world.route_length_m;
    const double run_m = o.trajectory.frames * o.trajectory.frame_spacing_m;
    // A tour drives the inner streets of a town sized by this loop length (the inner streets
    // are about 3.4x the loop): an eighth of the run makes it pass each street about 2.4 times.
    if (o.trajectory.route_mode == RouteMode::kTour) return std::max(250.0, 0.12 * run_m);
    return std::max(250.0, 0.8 * run_m);
}

std::string RunName(int index) {
    char buf[16];
    std::snprintf(buf, sizeof(buf), "%02d", index);
    return buf;
}

Status WriteSimDataset(const SimOptions& options, const std::string& out_dir,
                       const SimProgressFn& progress) {
    auto built = SimScene::Build(options);
    if (!built.ok()) return built.status();
    const SimScene& scene = **built;
    const SimOptions& o = scene.options();

    const fs::path root(out_dir);
    std::error_code ec;
    fs::create_directories(root / "poses", ec);
    if (ec) return Status::BadInput(out_dir + ": cannot create directory: " + ec.message());

    const CameraIntrinsics intr = o.rig.camera.Intrinsics();
    const Eigen::Isometry3d T_cam0_lidar = o.rig.T_cam0_lidar();
    const int runs = scene.runs();
    SimProgress prog{0, runs * o.trajectory.frames};
    std::mutex progress_mutex;
    std::atomic<int> done{0};

    for (int r = 0; r < runs; ++r) {
        const std::string name = RunName(r);
        const fs::path seq = root / "sequences" / name;
        fs::create_directories(seq / "velodyne", ec);
        if (o.write_images) fs::create_directories(seq / "image_2", ec);
        if (ec)
            return Status::BadInput(seq.string() + ": cannot create directory: " + ec.message());
        const RunTrajectory& traj = scene.trajectory(r);

        std::vector<Eigen::Isometry3d> cam0, cam0_odom;
        const Eigen::Isometry3d T_lidar_cam0 = T_cam0_lidar.inverse();
        for (const auto& T : traj.T_world_lidar) cam0.push_back(T * T_lidar_cam0);
        for (const auto& T : traj.T_world_lidar_odom) cam0_odom.push_back(T * T_lidar_cam0);
        if (Status s = kitti::WritePoses((root / "poses" / (name + ".txt")).string(), cam0);
            !s.ok())
            return s;
        if (o.write_odometry) {
            if (Status s =
                    kitti::WritePoses((root / "poses" / (name + "_odom.txt")).string(), cam0_odom);
                !s.ok())
                return s;
        }
        if (Status s = kitti::WriteCalib((seq / "calib.txt").string(), intr.K,
                                         o.rig.cam2_baseline_m, T_cam0_lidar);
            !s.ok())
            return s;
        if (Status s = kitti::WriteTimes((seq / "times.txt").string(), traj.times_s); !s.ok())
            return s;

        std::vector<Status> frame_status(o.trajectory.frames);
        tbb::parallel_for(0, o.trajectory.frames, [&](int i) {
            const SimFrame frame = scene.Render(r, i, /*scan=*/true, o.write_images);
            const std::string stem = kitti::FrameStem(i);
            Status s = kitti::WriteVelodyne((seq / "velodyne" / (stem + ".bin")).string(),
                                            frame.scan.points);
            if (s.ok() && o.write_images) {
                const std::string path = (seq / "image_2" / (stem + ".png")).string();
                if (!cv::imwrite(path, frame.image.bgr,
                                 {cv::IMWRITE_PNG_COMPRESSION, o.png_compression}))
                    s = Status::Internal(path + ": cannot write image");
            }
            frame_status[i] = s;
            const int n = ++done;
            if (progress) {
                std::lock_guard<std::mutex> lock(progress_mutex);
                prog.frames_done = std::max(prog.frames_done, n);
                progress(prog);
            }
        });
        for (const auto& s : frame_status)
            if (!s.ok()) return s;
    }
    std::ofstream f(root / "dataset.json", std::ios::trunc);
    if (!f) return Status::BadInput((root / "dataset.json").string() + ": cannot write");
    f << DescribeDataset(o, scene.town()).dump(2) << "\n";
    return f ? Status::Ok() : Status::Internal((root / "dataset.json").string() + ": write failed");
}

}  // namespace coral::sim
