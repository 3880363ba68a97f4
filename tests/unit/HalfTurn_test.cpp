// HalfTurn (common/elevation): a robot-centred observation turned by 180 degrees maps each cell
// onto the cell at the mirrored position, with its projection, and the cells still describe the
// same points in the LiDAR frame; forward windows are refused.
#include <gtest/gtest.h>

#include "common/elevation/HalfTurn.hpp"

namespace coral {
namespace {

PlaceObservation Centred(int rows, int cols) {
    PlaceObservation o;
    ElevationImage& e = o.elevation;
    e.config.rows = rows;
    e.config.cols = cols;
    e.config.cell_size_m = 1.0;
    e.config.forward = false;
    e.grey = cv::Mat(rows, cols, CV_8UC1);
    e.valid = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(255));
    e.height_m = cv::Mat(rows, cols, CV_32FC1);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            e.grey.at<uint8_t>(r, c) = static_cast<uint8_t>(1 + r * cols + c);
            e.height_m.at<float>(r, c) = 0.1f * (r * cols + c);
        }
    e.T_lidar_window.translation() << 0.3, -0.2, 0.0;
    o.projection.rows = rows;
    o.projection.cols = cols;
    for (int i = 0; i < rows * cols; ++i) {
        o.projection.grid_xy.push_back(0.01f * i);
        o.projection.grid_xy.push_back(-0.01f * i);
        o.projection.mask.push_back(i % 3 == 0);
    }
    return o;
}

TEST(HalfTurn, MirrorsEveryCellAndItsProjection) {
    const PlaceObservation o = Centred(4, 6);
    auto turned = HalfTurn(o);
    ASSERT_TRUE(turned.ok()) << turned.status().ToString();
    const ElevationImage& t = turned->elevation;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 6; ++c) {
            const int rr = 3 - r, cc = 5 - c;
            EXPECT_EQ(t.grey.at<uint8_t>(r, c), o.elevation.grey.at<uint8_t>(rr, cc));
            EXPECT_EQ(t.height_m.at<float>(r, c), o.elevation.height_m.at<float>(rr, cc));
            const int i = r * 6 + c, j = rr * 6 + cc;
            EXPECT_EQ(turned->projection.grid_xy[2 * i], o.projection.grid_xy[2 * j]);
            EXPECT_EQ(turned->projection.grid_xy[2 * i + 1], o.projection.grid_xy[2 * j + 1]);
            EXPECT_EQ(turned->projection.mask[i], o.projection.mask[j]);
            // The turned cell describes the same point of the LiDAR frame as the original one.
            const Eigen::Vector2d a = t.CellCentre(r, c), b = o.elevation.CellCentre(rr, cc);
            const Eigen::Vector3d pa = t.T_lidar_window * Eigen::Vector3d(a.x(), a.y(), 0);
            const Eigen::Vector3d pb =
                o.elevation.T_lidar_window * Eigen::Vector3d(b.x(), b.y(), 0);
            EXPECT_LT((pa - pb).norm(), 1e-9) << r << "," << c;
        }
    // Twice is the identity.
    auto back = HalfTurn(*turned);
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(cv::norm(back->elevation.grey, o.elevation.grey, cv::NORM_INF), 0.0);
    EXPECT_EQ(back->projection.grid_xy, o.projection.grid_xy);
    EXPECT_TRUE(back->elevation.T_lidar_window.isApprox(o.elevation.T_lidar_window, 1e-12));
}

TEST(HalfTurn, RefusesAForwardWindow) {
    PlaceObservation o = Centred(4, 4);
    o.elevation.config.forward = true;
    EXPECT_EQ(HalfTurn(o).status().code(), StatusCode::kBadInput);
}

}  // namespace
}  // namespace coral
