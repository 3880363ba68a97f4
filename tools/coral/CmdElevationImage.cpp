// coral elevation-image: the elevation image of one dataset frame (the N scans up to it fused
// with their poses, exactly as the server does) and, optionally, the camera image with every
// projected cell drawn on it, so that a person can check the BEV-to-camera alignment.
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/elevation/DatasetObservation.hpp"
#include "common/elevation/ElevationYaml.hpp"
#include "tools/coral/Command.hpp"

namespace {

struct Args {
    std::string dataset, run, out, overlay, config;
    int frame = 0;
    int accumulate = 10;
    int scale = 1;
    bool odometry = false;
};

// Camera image with a dot per projected cell, coloured by the cell's height (turbo: low blue,
// high red) over the image's grey range.
cv::Mat DrawOverlay(const coral::PlaceObservation& obs) {
    cv::Mat img = obs.image.clone();
    const auto& g = obs.projection;
    const auto& cfg = obs.elevation.config;
    cv::Mat lut(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) lut.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    cv::Mat colours;
    cv::applyColorMap(lut, colours, cv::COLORMAP_TURBO);
    const int radius = std::max(1, img.cols / 400);
    for (int r = 0; r < g.rows; ++r) {
        for (int c = 0; c < g.cols; ++c) {
            const size_t i = static_cast<size_t>(r) * g.cols + c;
            if (!g.mask[i]) continue;
            // Inverse of x = (2u + 1) / W - 1 (align_corners = false).
            const double u = ((g.grid_xy[2 * i] + 1.0) * img.cols - 1.0) / 2.0;
            const double v = ((g.grid_xy[2 * i + 1] + 1.0) * img.rows - 1.0) / 2.0;
            const int grey = cfg.HeightToGrey(obs.elevation.height_m.at<float>(r, c));
            const cv::Vec3b col = colours.at<cv::Vec3b>(0, grey);
            cv::circle(
                img, cv::Point(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))),
                radius, cv::Scalar(col[0], col[1], col[2]), cv::FILLED);
        }
    }
    const std::string label = std::to_string(g.NumValid()) + " cells projected (colour = height " +
                              std::to_string(cfg.min_height_m).substr(0, 4) + ".." +
                              std::to_string(cfg.max_height_m).substr(0, 3) + " m)";
    cv::putText(img, label, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0),
                3);
    cv::putText(img, label, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1);
    return img;
}

int Run(const Args& a) {
    auto fail = [](const std::string& m) {
        std::cerr << "coral elevation-image: error: " << m << "\n";
        return 2;
    };
    coral::ObservationConfig config;
    if (!a.config.empty()) {
        auto loaded = coral::LoadObservationConfig(a.config);
        if (!loaded.ok()) return fail(loaded.status().ToString());
        config = *loaded;
    }
    auto opened = coral::Dataset::Open(a.dataset);
    if (!opened.ok()) return fail(opened.status().ToString());
    coral::DatasetObservationOptions options;
    options.accumulate_scans = a.accumulate;
    options.use_odometry = a.odometry;
    options.with_image = !a.overlay.empty();
    options.progress = [](int done, int total) {
        if (total < 2) return;
        const int width = 30, filled = done * width / total;
        std::cerr << "\rfusing scans [" << std::string(filled, '#')
                  << std::string(width - filled, ' ') << "] " << done << "/" << total
                  << (done == total ? "\n" : "") << std::flush;
    };
    auto obs = coral::ObservationFromDataset(**opened, a.run, a.frame, options, config);
    if (!obs.ok()) return fail(obs.status().ToString());

    cv::Mat out = obs->elevation.grey;
    if (a.scale > 1) cv::resize(out, out, cv::Size(), a.scale, a.scale, cv::INTER_NEAREST);
    if (!cv::imwrite(a.out, out)) return fail("cannot write " + a.out);
    const int valid = cv::countNonZero(obs->elevation.valid);
    std::cout << a.out << ": " << obs->elevation.grey.cols << "x" << obs->elevation.grey.rows
              << " cells, " << valid << " observed or filled\n";
    if (!a.overlay.empty()) {
        if (obs->image.empty()) return fail("frame has no camera image for --overlay");
        if (!cv::imwrite(a.overlay, DrawOverlay(*obs))) return fail("cannot write " + a.overlay);
        std::cout << a.overlay << ": " << obs->projection.NumValid() << " of " << valid
                  << " cells project into the " << obs->image.cols << "x" << obs->image.rows
                  << " image\n";
    }
    return 0;
}

coral::tools::Registration reg{
    "elevation-image", [](CLI::App& app, int& exit_code) {
        auto args = std::make_shared<Args>();
        auto* sub = app.add_subcommand(
            "elevation-image",
            "Write the elevation image of a dataset frame (the N scans up to it fused with their "
            "poses) and optionally the camera image with the projected cells drawn on it");
        sub->add_option("--dataset", args->dataset, "Dataset directory (simulated or KITTI layout)")
            ->required()
            ->check(CLI::ExistingDirectory);
        sub->add_option("--run", args->run, "Run (sequence) name, e.g. 00")->required();
        sub->add_option("--frame", args->frame, "Frame index in the run")
            ->required()
            ->check(CLI::NonNegativeNumber);
        sub->add_option("--accumulate", args->accumulate,
                        "Number of scans up to the frame to fuse (with their poses)")
            ->capture_default_str()
            ->check(CLI::Range(1, 1000));
        sub->add_option("--out", args->out,
                        "Output PNG: grey = height relative to the LiDAR, 0 = unobserved")
            ->required();
        sub->add_option("--overlay", args->overlay,
                        "Also write the camera image with every projected cell as a dot coloured "
                        "by height (PNG)");
        sub->add_option("--scale", args->scale,
                        "Enlarge the elevation PNG by this factor (nearest)")
            ->capture_default_str()
            ->check(CLI::Range(1, 16));
        sub->add_option("--config", args->config,
                        "YAML file with an `elevation:` section (map and image settings)")
            ->check(CLI::ExistingFile);
        sub->add_flag("--odometry", args->odometry,
                      "Use the drifting odometry poses (<run>_odom.txt) instead of ground truth");
        sub->callback([args, &exit_code] { exit_code = Run(*args); });
    }};

}  // namespace
