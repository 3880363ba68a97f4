// The window images (common/elevation/ElevationImage.cpp) sample the map a row of window cells
// at a time through ElevationMap::HeightsAt; this checks, on a fused street map that has
// scrolled (a wrapped circular grid), that they give exactly the images of the plain
// per-sample CellAt loop they replaced (kept here as the reference): the same grey, validity and
// height bits, for the network's image and the geometry image, centred and forward windows,
// map-cell and coarser window cells, several headings, a window reaching past the map.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "common/elevation/ElevationImage.hpp"
#include "common/elevation/ElevationMap.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace coral {
namespace {

// The sampler before HeightsAt: sub x sub points per window cell, each looked up with CellAt.
ElevationImage Reference(const ElevationMap& map, const Eigen::Isometry3d& T_world_lidar,
                         const ElevationImageConfig& config, int sub, bool mean) {
    ElevationImage out;
    out.config = config;
    const Eigen::Isometry3d T_world_window = HeadingFrame(T_world_lidar);
    out.grey = cv::Mat::zeros(config.rows, config.cols, CV_8UC1);
    out.valid = cv::Mat::zeros(config.rows, config.cols, CV_8UC1);
    out.height_m = cv::Mat(config.rows, config.cols, CV_32FC1,
                           cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    const Eigen::Matrix2d R = T_world_window.linear().topLeftCorner<2, 2>();
    const Eigen::Vector2d t = T_world_window.translation().head<2>();
    const double step = config.cell_size_m / sub;
    for (int r = 0; r < config.rows; ++r)
        for (int c = 0; c < config.cols; ++c) {
            const Eigen::Vector2d centre = WindowCellCentre(config, r, c);
            double best = -std::numeric_limits<double>::infinity(), sum = 0.0;
            int hits = 0;
            for (int i = 0; i < sub; ++i)
                for (int j = 0; j < sub; ++j) {
                    const Eigen::Vector2d offset((i - 0.5 * (sub - 1)) * step,
                                                 (j - 0.5 * (sub - 1)) * step);
                    const Eigen::Vector2d p = t + R * (centre + offset);
                    const ElevationCell* cell = map.CellAt(p.x(), p.y());
                    if (!cell) continue;
                    ++hits;
                    sum += cell->height_m;
                    best = std::max(best, static_cast<double>(cell->height_m));
                }
            if (hits == 0) continue;
            const double h = (mean ? sum / hits : best) - T_world_lidar.translation().z();
            out.height_m.at<float>(r, c) = static_cast<float>(h);
            out.grey.at<uint8_t>(r, c) = config.HeightToGrey(h);
            out.valid.at<uint8_t>(r, c) = 255;
        }
    return out;
}

void ExpectSameBits(const cv::Mat& a, const cv::Mat& b, const char* what) {
    ASSERT_EQ(a.size(), b.size()) << what;
    ASSERT_EQ(a.type(), b.type()) << what;
    ASSERT_TRUE(a.isContinuous() && b.isContinuous());
    EXPECT_EQ(std::memcmp(a.data, b.data, a.total() * a.elemSize()), 0) << what;
}

TEST(WindowSampling, RowsThroughHeightsAtEqualThePerSampleLookups) {
    testing::Scene scene = testing::MakeStreet();
    testing::LidarModel lidar;
    lidar.azimuth_steps = 900;
    std::mt19937 rng(5);
    ElevationMapConfig map_config;
    map_config.size_cells = 160;  // 80 m: the 1 m x 80 window reaches past it at some headings
    ElevationMap map(map_config);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int k = 0; k < 12; ++k) {  // 2.5 m per scan: the grid scrolls and wraps
        T = testing::StreetPose(scene, 2.5 * k, 0.2 * std::sin(0.7 * k), 0.04 * k);
        const testing::Scan scan = testing::ScanScene(scene, T, lidar, rng);
        ASSERT_TRUE(map.Integrate(scan.cloud, T, (k + 1) * 100'000'000LL).ok());
    }
    int compared = 0;
    for (double yaw : {0.0, 0.37, 2.9, -1.2}) {
        Eigen::Isometry3d pose = T;
        pose.linear() =
            Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T.linear();
        for (bool forward : {false, true})
            for (double cell : {0.5, 1.0}) {
                ElevationImageConfig config;
                config.rows = config.cols = 80;
                config.cell_size_m = cell;
                config.forward = forward;
                config.fill_unobserved = false;  // the fill is the same code after either sampler
                const int sub = static_cast<int>(std::lround(cell / map_config.cell_size_m));
                const ElevationImage image = BuildElevationImage(map, pose, config);
                const ElevationImage want = Reference(map, pose, config, std::max(1, sub), false);
                ExpectSameBits(image.grey, want.grey, "elevation grey");
                ExpectSameBits(image.valid, want.valid, "elevation valid");
                ExpectSameBits(image.height_m, want.height_m, "elevation height");
                const ElevationImage geometry = BuildGeometryImage(map, pose, config);
                const ElevationImage want_geometry =
                    Reference(map, pose, config, std::max(2, 2 * sub), true);
                ExpectSameBits(geometry.grey, want_geometry.grey, "geometry grey");
                ExpectSameBits(geometry.valid, want_geometry.valid, "geometry valid");
                ExpectSameBits(geometry.height_m, want_geometry.height_m, "geometry height");
                EXPECT_GT(cv::countNonZero(want.valid), 500);
                ++compared;
            }
    }
    EXPECT_EQ(compared, 16);
}

TEST(WindowSampling, HeightsAtAnswersAsCellAt) {
    ElevationMapConfig c;
    c.ray_tracing = false;
    c.size_cells = 20;
    ElevationMap map(c);
    ASSERT_TRUE(map.Integrate(LidarCloud{{1.25f, -0.25f, -1.0f, 0.f}, {-3.75f, 2.75f, 0.5f, 0.f}},
                              Eigen::Isometry3d::Identity(), 1)
                    .ok());
    std::vector<double> x, y;
    for (double v = -7.0; v <= 7.0; v += 0.25)
        for (double w = -7.0; w <= 7.0; w += 0.25) {
            x.push_back(v);
            y.push_back(w);
        }
    x.push_back(1e12);  // far outside
    y.push_back(-1e12);
    for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -1e308 * 10}) {
        x.push_back(bad);  // not finite: no cell, and nothing read outside the grid
        y.push_back(0.25);
    }
    std::vector<float> h(x.size());
    std::vector<int> hit(x.size());
    map.HeightsAt(x.data(), y.data(), x.size(), h.data(), hit.data());
    int hits = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        const ElevationCell* cell = map.CellAt(x[i], y[i]);
        ASSERT_EQ(hit[i], cell ? 1 : 0) << x[i] << ", " << y[i];
        EXPECT_EQ(h[i], cell ? cell->height_m : 0.f);
        hits += hit[i];
    }
    EXPECT_GE(hits, 4);  // the 2 x 2 samples in a fused point's 0.5 m cell
}

}  // namespace
}  // namespace coral
