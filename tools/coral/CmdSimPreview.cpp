// coral sim-preview: PNGs a person can look at: the same place in two runs (two conditions), the
// LiDAR scan from above, and the scan projected into the image (checks calib.txt).
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/dataset/Dataset.hpp"
#include "tools/coral/Command.hpp"

namespace {

struct PreviewArgs {
    std::string dataset, out, runs;
    int frame = 0;
    double bev_range_m = 40.0;
};

cv::Mat BirdsEye(const coral::LidarCloud& cloud, double range_m) {
    const double res = 0.1;
    const int n = static_cast<int>(2 * range_m / res);
    cv::Mat height(n, n, CV_8UC1, cv::Scalar(0)), hit(n, n, CV_8UC1, cv::Scalar(0));
    for (const auto& p : cloud) {
        // Up in the image = forward (+x), left = +y.
        const int r = static_cast<int>((range_m - p.x) / res),
                  c = static_cast<int>((range_m - p.y) / res);
        if (r < 0 || c < 0 || r >= n || c >= n) continue;
        const int g = std::clamp(static_cast<int>((p.z + 2.5) / 8.0 * 255.0), 1, 255);
        uint8_t& h = height.at<uint8_t>(r, c);
        h = std::max<uint8_t>(h, static_cast<uint8_t>(g));
        hit.at<uint8_t>(r, c) = 255;
    }
    cv::Mat colour;
    cv::applyColorMap(height, colour, cv::COLORMAP_TURBO);
    colour.setTo(cv::Scalar(0, 0, 0), hit == 0);
    cv::circle(colour, cv::Point(n / 2, n / 2), 4, cv::Scalar(255, 255, 255), -1);
    return colour;
}

cv::Mat Overlay(const coral::Frame& f) {
    cv::Mat img = f.image.clone();
    const Eigen::Isometry3d T_camera_lidar = f.T_lidar_camera.inverse();
    for (const auto& p : f.cloud) {
        const Eigen::Vector3d q = T_camera_lidar * Eigen::Vector3d(p.x, p.y, p.z);
        if (q.z() < 0.5) continue;
        const Eigen::Vector3d uv = f.intrinsics.K * q;
        const int u = static_cast<int>(std::lround(uv.x() / uv.z())),
                  v = static_cast<int>(std::lround(uv.y() / uv.z()));
        if (u < 0 || v < 0 || u >= img.cols || v >= img.rows) continue;
        const int g = std::clamp(static_cast<int>(q.z() / 40.0 * 255.0), 0, 255);
        cv::Mat px(1, 1, CV_8UC1, cv::Scalar(g)), c;
        cv::applyColorMap(px, c, cv::COLORMAP_JET);
        img.at<cv::Vec3b>(v, u) = c.at<cv::Vec3b>(0, 0);
    }
    return img;
}

// Ground-truth trajectories of every run seen from above (1 px = 0.5 m), run colours in order;
// the chosen frame is circled.
cv::Mat RouteMap(const coral::Dataset& ds, const Eigen::Vector3d& mark) {
    Eigen::AlignedBox2d box;
    for (const auto& r : ds.runs())
        for (const auto& T : ds.PosesWorldLidar(r.name)) box.extend(T.translation().head<2>());
    const double res = 0.5, pad = 20.0;
    const int w = static_cast<int>((box.sizes().x() + 2 * pad) / res) + 1;
    const int h = static_cast<int>((box.sizes().y() + 2 * pad) / res) + 1;
    cv::Mat img(std::min(h, 4000), std::min(w, 4000), CV_8UC3, cv::Scalar(255, 255, 255));
    auto px = [&](const Eigen::Vector3d& p) {
        return cv::Point(static_cast<int>((p.x() - box.min().x() + pad) / res),
                         img.rows - 1 - static_cast<int>((p.y() - box.min().y() + pad) / res));
    };
    const cv::Scalar colours[] = {
        {200, 60, 0}, {0, 140, 255}, {60, 160, 0}, {180, 0, 180}, {0, 0, 220}};
    int k = 0;
    for (const auto& r : ds.runs()) {
        const auto& poses = ds.PosesWorldLidar(r.name);
        for (size_t i = 1; i < poses.size(); ++i)
            cv::line(img, px(poses[i - 1].translation()), px(poses[i].translation()),
                     colours[k % 5], 1, cv::LINE_AA);
        if (!poses.empty()) cv::circle(img, px(poses.front().translation()), 3, colours[k % 5], -1);
        ++k;
    }
    cv::circle(img, px(mark), 8, cv::Scalar(0, 0, 0), 2);
    return img;
}

int RunPreview(const PreviewArgs& a) {
    auto fail = [](const std::string& m) {
        std::cerr << "coral sim-preview: error: " << m << "\n";
        return 2;
    };
    auto opened = coral::Dataset::Open(a.dataset);
    if (!opened.ok()) return fail(opened.status().ToString());
    const auto& ds = *opened;
    std::vector<std::string> runs;
    std::stringstream ss(a.runs);
    for (std::string r; std::getline(ss, r, ',');)
        if (!r.empty()) runs.push_back(r);
    if (runs.empty())
        for (const auto& r : ds->runs()) runs.push_back(r.name);
    if (runs.size() > 2) runs.resize(2);
    for (const auto& r : runs)
        if (!ds->Run(r).ok()) return fail(ds->Run(r).status().ToString());

    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    if (ec) return fail(a.out + ": " + ec.message());
    auto first = ds->Load(runs[0], a.frame);
    if (!first.ok()) return fail(first.status().ToString());
    const auto& info0 = ds->Run(runs[0]).value();
    auto save = [&](const std::string& name, const cv::Mat& img) {
        const std::string path = (std::filesystem::path(a.out) / name).string();
        if (!cv::imwrite(path, img)) return false;
        std::cout << path << "\n";
        return true;
    };
    auto stem = [](const coral::RunInfo& r, int frame) {
        return r.name + "_" + r.condition + "_" + std::to_string(frame);
    };
    bool ok = save(stem(info0, a.frame) + ".png", first->image) &&
              save("bev_" + stem(info0, a.frame) + ".png", BirdsEye(first->cloud, a.bev_range_m)) &&
              save("overlay_" + stem(info0, a.frame) + ".png", Overlay(*first));
    ok = ok && save("route_map.png", RouteMap(*ds, first->T_world_lidar.translation()));
    if (runs.size() == 2) {
        // The frame of the second run nearest to the first run's position.
        const auto& poses = ds->PosesWorldLidar(runs[1]);
        int best = 0;
        double best_d = 1e18;
        for (size_t k = 0; k < poses.size(); ++k) {
            const double d = (poses[k].translation() - first->T_world_lidar.translation()).norm();
            if (d < best_d) best_d = d, best = static_cast<int>(k);
        }
        auto second = ds->Load(runs[1], best);
        if (!second.ok()) return fail(second.status().ToString());
        const auto& info1 = ds->Run(runs[1]).value();
        ok = ok && save(stem(info1, best) + ".png", second->image) &&
             save("bev_" + stem(info1, best) + ".png", BirdsEye(second->cloud, a.bev_range_m));
        std::cout << "run " << runs[1] << " frame " << best << " is " << best_d << " m from run "
                  << runs[0] << " frame " << a.frame << "\n";
    }
    return ok ? 0 : fail("cannot write PNG files to " + a.out);
}

coral::tools::Registration reg{
    "sim-preview", [](CLI::App& app, int& exit_code) {
        auto args = std::make_shared<PreviewArgs>();
        auto* sub = app.add_subcommand(
            "sim-preview",
            "Save PNGs of one place: the camera image of a frame in two runs (nearest frame by "
            "ground-truth position), LiDAR bird's-eye views, the scan projected into the "
            "image and a map of every run's trajectory (route_map.png)");
        sub->add_option("--dataset", args->dataset, "Dataset directory (simulated or KITTI)")
            ->required();
        sub->add_option("--frame", args->frame, "Frame index in the first run")
            ->capture_default_str()
            ->check(CLI::NonNegativeNumber);
        sub->add_option("--runs", args->runs, "Two runs, comma-separated (default: the first two)");
        sub->add_option("--out", args->out, "Output directory for the PNGs")->required();
        sub->add_option("--bev-range", args->bev_range_m, "Half-width of the bird's-eye view [m]")
            ->capture_default_str()
            ->check(CLI::Range(5.0, 150.0));
        sub->callback([args, &exit_code] { exit_code = RunPreview(*args); });
    }};

}  // namespace
