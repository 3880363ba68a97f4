// HeightField (common/registration): the batch sampler the refinement's passes use gives, for
// every point, exactly what the per-point SampleWithGradient gives (the same bits, or NaN where
// it fails), inside, on the border of the valid area, outside the window and far away.
#include "common/registration/HeightField.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <tuple>

#include "tests/unit/ElevationTown.hpp"

namespace coral {
namespace {

void ExpectBatchEqualsPointwise(const HeightField& field, double c, double s, double tx, double ty,
                                const std::vector<double>& qx, const std::vector<double>& qy) {
    const size_t n = qx.size();
    std::vector<double> px(n), py(n);
    std::vector<float> h(n), gx(n), gy(n);
    field.SampleWithGradients(qx.data(), qy.data(), n, c, s, tx, ty, px.data(), py.data(), h.data(),
                              gx.data(), gy.data());
    int found = 0;
    for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d p(c * qx[i] - s * qy[i] + tx, s * qx[i] + c * qy[i] + ty);
        EXPECT_EQ(px[i], p.x());
        EXPECT_EQ(py[i], p.y());
        double ph;
        Eigen::Vector2d g;
        if (!field.SampleWithGradient(p, ph, g)) {
            EXPECT_TRUE(std::isnan(h[i])) << "point " << p.transpose() << " got " << h[i];
            continue;
        }
        ++found;
        ASSERT_FALSE(std::isnan(h[i])) << "point " << p.transpose();
        EXPECT_EQ(static_cast<double>(h[i]), ph);
        EXPECT_EQ(static_cast<double>(gx[i]), g.x());
        EXPECT_EQ(static_cast<double>(gy[i]), g.y());
    }
    if (std::abs(tx) < 100 && std::abs(ty) < 100) {
        EXPECT_GT(found, static_cast<int>(n) / 10);
    }
    // SampleHeights against Sample, at the same points.
    std::vector<double> hs(n);
    field.SampleHeights(qx.data(), qy.data(), n, c, s, tx, ty, hs.data());
    int heights = 0;
    for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d p(c * qx[i] - s * qy[i] + tx, s * qx[i] + c * qy[i] + ty);
        double ph;
        if (!field.Sample(p, ph)) {
            EXPECT_TRUE(std::isnan(hs[i])) << "point " << p.transpose() << " got " << hs[i];
            continue;
        }
        ++heights;
        EXPECT_EQ(hs[i], ph) << "point " << p.transpose();
    }
    EXPECT_GE(heights, found);  // Sample needs the four cells, SampleWithGradient their neighbours
}

TEST(HeightField, BatchSamplesEqualPointwiseSamplesBitForBit) {
    const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const ElevationImage image = test::HandMade(test::Town(7), T);
    for (double smooth : {0.0, 0.5, 1.5}) {
        const HeightField field(image, smooth);
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> coord(-50.0, 50.0);  // the window is +-40 m
        std::vector<double> qx, qy;
        for (int i = 0; i < 4001; ++i) {  // odd: the vector loop's remainder is run too
            qx.push_back(coord(rng));
            qy.push_back(coord(rng));
        }
        // Exactly on cell centres and borders (integral and half-integral metres).
        for (int i = -83; i <= 83; ++i)
            for (int j = -83; j <= 83; ++j) {
                qx.push_back(0.5 * i);
                qy.push_back(0.5 * j);
            }
        for (double yaw : {0.0, 0.3, -2.0, M_PI}) {
            ExpectBatchEqualsPointwise(field, std::cos(yaw), std::sin(yaw), 1.25, -3.5, qx, qy);
        }
        ExpectBatchEqualsPointwise(field, 1.0, 0.0, 1e9, 0.0, qx, qy);     // all outside
        ExpectBatchEqualsPointwise(field, 1.0, 0.0, 1e13, -1e13, qx, qy);  // beyond the guard
        const double nan = std::nan("");
        for (auto [c, s, tx] : {std::tuple{nan, 0.0, 0.0}, std::tuple{1.0, nan, 0.0},
                                std::tuple{1.0, 0.0, nan}, std::tuple{2.0, 0.0, 0.0}}) {
            std::vector<double> px(qx.size()), py(qx.size());
            std::vector<float> h(qx.size()), gx(qx.size()), gy(qx.size());
            field.SampleWithGradients(qx.data(), qy.data(), qx.size(), c, s, tx, 0.0, px.data(),
                                      py.data(), h.data(), gx.data(), gy.data());
            for (float v : h) ASSERT_TRUE(std::isnan(v)) << "c " << c << " s " << s;
            // SampleHeights takes such a pose point by point, as Sample does.
            std::vector<double> hs(qx.size());
            field.SampleHeights(qx.data(), qy.data(), qx.size(), c, s, tx, 0.0, hs.data());
            for (size_t i = 0; i < qx.size(); ++i) {
                double ph;
                const bool ok =
                    field.Sample({c * qx[i] - s * qy[i] + tx, s * qx[i] + c * qy[i]}, ph);
                ASSERT_EQ(ok, !std::isnan(hs[i])) << "c " << c << " s " << s;
                if (ok) {
                    ASSERT_EQ(hs[i], ph);
                }
            }
        }
    }
}

TEST(HeightField, BatchSamplesAreNaNWithoutGradients) {
    const ElevationImage image = test::HandMade(test::Town(7), Eigen::Isometry3d::Identity());
    const HeightField field(image, 0.0, false);
    const std::vector<double> q = {0.0, 1.0, -2.5};
    std::vector<double> px(3), py(3);
    std::vector<float> h(3, 0.f), gx(3), gy(3);
    field.SampleWithGradients(q.data(), q.data(), 3, 1.0, 0.0, 0.0, 0.0, px.data(), py.data(),
                              h.data(), gx.data(), gy.data());
    for (float v : h) EXPECT_TRUE(std::isnan(v));
}

// The heights are the grey levels' (through GreyToHeightTable), 0 and invalid where a cell has
// no data; the stored geometry decodes to the same heights.
TEST(HeightField, HeightsAreTheGreyLevelsHeights) {
    const ElevationImage image = test::HandMade(test::Town(7), Eigen::Isometry3d::Identity());
    const HeightField field(image, 0.0, false);
    int valid = 0;
    for (int r = 0; r < image.grey.rows; ++r)
        for (int c = 0; c < image.grey.cols; ++c) {
            const uint8_t g = image.grey.at<uint8_t>(r, c);
            ASSERT_EQ(field.valid(r, c), g != 0);
            EXPECT_EQ(field.height(r, c),
                      g ? static_cast<float>(image.config.GreyToHeight(g)) : 0.f);
            valid += g != 0;
        }
    EXPECT_GT(valid, image.grey.rows * image.grey.cols / 10);
    const std::array<float, 256> table = image.config.GreyToHeightTable();
    EXPECT_TRUE(std::isnan(table[0]));
    for (int v = 1; v < 256; ++v)
        EXPECT_EQ(table[v], static_cast<float>(image.config.GreyToHeight(static_cast<uint8_t>(v))));
}

}  // namespace
}  // namespace coral
