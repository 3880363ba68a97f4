// The one reader over the KITTI odometry layout, simulated (dataset.json) or real.
#include "common/dataset/Dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/dataset/KittiFiles.hpp"
#include "common/dataset/RunTableDataset.hpp"

namespace coral {
namespace {

namespace fs = std::filesystem;

Result<RunTable> LoadRun(const fs::path& root, RunInfo info) {
    RunTable run;
    const fs::path seq = root / "sequences" / info.name;
    auto calib = kitti::ReadCalib((seq / "calib.txt").string());
    if (!calib.ok()) return calib.status();
    run.T_lidar_camera = calib->T_lidar_camera();

    const std::string pose_path = (root / "poses" / (info.name + ".txt")).string();
    auto poses = kitti::ReadPoses(pose_path);
    if (!poses.ok()) return poses.status();
    if (poses->empty()) return Status::BadInput(pose_path + ": no poses");
    const Eigen::Isometry3d& Tr = calib->T_cam0_lidar;
    for (const auto& T_world_cam0 : *poses) run.T_world_lidar.push_back(T_world_cam0 * Tr);

    const std::string times_path = (seq / "times.txt").string();
    auto times = kitti::ReadTimes(times_path);
    if (!times.ok()) return times.status();
    if (times->size() != poses->size())
        return Status::BadInput(times_path + ": " + std::to_string(times->size()) +
                                " timestamps but " + pose_path + " has " +
                                std::to_string(poses->size()) + " poses");
    run.stamps = StampsFromSeconds(*times);

    const fs::path odom_path = root / "poses" / (info.name + "_odom.txt");
    if (fs::exists(odom_path)) {
        auto odom = kitti::ReadPoses(odom_path.string());
        if (!odom.ok()) return odom.status();
        if (odom->size() != poses->size())
            return Status::BadInput(odom_path.string() + ": " + std::to_string(odom->size()) +
                                    " poses, expected " + std::to_string(poses->size()));
        for (const auto& T_world_cam0 : *odom) run.T_world_lidar_odom.push_back(T_world_cam0 * Tr);
        info.has_odometry = true;
    }

    run.intrinsics.K = calib->K();
    run.intrinsics.distortion.clear();  // KITTI images are rectified
    const fs::path first_image = seq / "image_2" / (kitti::FrameStem(0) + ".png");
    if (fs::exists(first_image)) {
        auto size = kitti::ReadPngSize(first_image.string());
        if (!size.ok()) return size.status();
        run.intrinsics.width = (*size)(0);
        run.intrinsics.height = (*size)(1);
    }
    info.num_frames = static_cast<int>(poses->size());
    run.info = std::move(info);
    return run;
}

// Every tool fuses scans into a world whose z axis is up (height = z: elevation map, place
// spacing in x-y, positives by x-y distance). Real KITTI's world is cam0 at frame 0 (x right,
// y down, z forward): such a world is turned, not moved, so that the first run's first LiDAR
// frame has the world's axes. One rotation for the whole dataset, so runs sharing a world still
// share it (and KITTI's sequences, each in its own cam0 world, all get the same turn).
void LevelWorld(std::vector<RunTable>& runs) {
    if (runs.empty() || runs.front().T_world_lidar.empty()) return;
    const Eigen::Matrix3d R_world_first = runs.front().T_world_lidar.front().linear();
    if (R_world_first(2, 2) > 0.9) return;  // z up already (simulated datasets)
    Eigen::Isometry3d T_level_world = Eigen::Isometry3d::Identity();
    T_level_world.linear() = R_world_first.transpose();
    for (RunTable& run : runs) {
        for (auto& T : run.T_world_lidar) T = T_level_world * T;
        for (auto& T : run.T_world_lidar_odom) T = T_level_world * T;
    }
}

class KittiLayoutDataset final : public RunTableDataset {
  public:
    using RunTableDataset::RunTableDataset;

    Result<Frame> Load(const std::string& name, int index, unsigned parts) const override {
        auto header = FrameHeader(name, index);
        if (!header.ok()) return header.status();
        Frame frame = std::move(header).value();
        const fs::path seq = fs::path(root()) / "sequences" / name;
        const std::string stem = kitti::FrameStem(index);
        if (parts & kFrameCloud) {
            auto cloud = kitti::ReadVelodyne((seq / "velodyne" / (stem + ".bin")).string());
            if (!cloud.ok()) return cloud.status();
            frame.cloud = std::move(cloud).value();
        }
        if (parts & kFrameImage) {
            const std::string path = (seq / "image_2" / (stem + ".png")).string();
            if (!fs::exists(path)) return Status::NotFound(path + ": no such image");
            frame.image = cv::imread(path, cv::IMREAD_COLOR);
            if (frame.image.empty()) return Status::BadInput(path + ": cannot decode image");
            frame.intrinsics.width = frame.image.cols;
            frame.intrinsics.height = frame.image.rows;
        }
        return frame;
    }
};

// Runs listed in dataset.json, in file order.
Result<std::vector<RunInfo>> ReadRunList(const fs::path& json_path) {
    std::ifstream f(json_path);
    if (!f) return Status::NotFound(json_path.string() + ": cannot open");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(f);
    } catch (const nlohmann::json::parse_error& e) {
        // e.what() names the line and column.
        return Status::BadInput(json_path.string() + ": " + e.what());
    }
    const std::string where = json_path.string() + ": ";
    if (!j.is_object() || !j.contains("runs") || !j["runs"].is_array())
        return Status::BadInput(where + "expected an object with a 'runs' array");
    std::vector<RunInfo> runs;
    for (size_t i = 0; i < j["runs"].size(); ++i) {
        const auto& r = j["runs"][i];
        const std::string at = where + "runs[" + std::to_string(i) + "]: ";
        if (!r.is_object() || !r.contains("name") || !r["name"].is_string())
            return Status::BadInput(at + "needs a string 'name'");
        RunInfo info;
        info.name = r["name"].get<std::string>();
        if (info.name.empty() || info.name.find('/') != std::string::npos || info.name == "..")
            return Status::BadInput(at + "bad run name '" + info.name + "'");
        for (const char* key : {"condition", "direction", "season"}) {
            if (!r.contains(key)) continue;
            if (!r[key].is_string()) return Status::BadInput(at + "'" + key + "' must be a string");
        }
        info.condition = r.value("condition", info.condition);
        info.direction = r.value("direction", info.direction);
        info.season = r.value("season", info.season);
        if (info.direction != "forward" && info.direction != "reverse")
            return Status::BadInput(at + "direction must be forward or reverse");
        runs.push_back(std::move(info));
    }
    if (runs.empty()) return Status::BadInput(where + "'runs' is empty");
    return runs;
}

}  // namespace

Result<std::shared_ptr<Dataset>> Dataset::Open(const std::string& dir) {
    const fs::path root(dir);
    std::error_code ec;
    if (!fs::is_directory(root, ec)) return Status::NotFound(dir + ": not a directory");
    const fs::path json_path = root / "dataset.json";
    const bool simulated = fs::exists(json_path);
    std::vector<RunInfo> infos;
    if (simulated) {
        auto listed = ReadRunList(json_path);
        if (!listed.ok()) return listed.status();
        infos = std::move(listed).value();
    } else {
        // Real KITTI: every sequence that has ground-truth poses (11-21 have none).
        const fs::path seq_dir = root / "sequences";
        if (!fs::is_directory(seq_dir, ec))
            return Status::NotFound(seq_dir.string() + ": no such directory (and no dataset.json)");
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(seq_dir, ec)) {
            if (!entry.is_directory()) continue;
            const std::string name = entry.path().filename().string();
            if (fs::exists(root / "poses" / (name + ".txt"))) names.push_back(name);
        }
        std::sort(names.begin(), names.end());
        if (names.empty())
            return Status::NotFound(seq_dir.string() +
                                    ": no sequence with a pose file poses/<name>.txt");
        for (auto& name : names) {
            RunInfo info;
            info.name = name;
            infos.push_back(std::move(info));
        }
    }
    std::vector<RunTable> runs;
    for (auto& info : infos) {
        auto run = LoadRun(root, std::move(info));
        if (!run.ok()) return run.status();
        runs.push_back(std::move(run).value());
    }
    LevelWorld(runs);
    return std::shared_ptr<Dataset>(
        std::make_shared<KittiLayoutDataset>(root.string(), simulated, std::move(runs)));
}

}  // namespace coral
