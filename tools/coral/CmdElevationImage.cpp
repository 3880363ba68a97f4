// coral elevation-image: the elevation image of one dataset frame (the N scans up to it fused
// with their poses, exactly as the server does) and, optionally, the camera image with every
// projected cell drawn on it, so that a person can check the BEV-to-camera alignment.
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/elevation/DatasetObservation.hpp"
#include "common/elevation/ElevationYaml.hpp"
#include "common/elevation/Overlay.hpp"
#include "tools/coral/Command.hpp"

namespace {

struct Args {
    std::string dataset, run, out, overlay, config;
    int frame = 0;
    int accumulate = 10;
    int scale = 1;
    bool odometry = false;
};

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
        if (!cv::imwrite(a.overlay, coral::DrawProjectionOverlay(*obs)))
            return fail("cannot write " + a.overlay);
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
