// Tuples from poses, in-batch tuple formation, hard-negative mining, validation recall and the
// augmentation crop.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <set>

#include "common/net/Layers.hpp"
#include "tools/train/Augment.hpp"
#include "tools/train/Batches.hpp"
#include "tools/train/Recall.hpp"

namespace coral::train {
namespace {

// Two runs along a straight 300 m road, a frame every 5 m; run "01" offset by 1 m sideways.
std::vector<SampleMeta> Route(bool second_reversed = false) {
    std::vector<SampleMeta> meta;
    for (int run = 0; run < 2; ++run)
        for (int i = 0; i < 60; ++i) {
            SampleMeta m;
            m.run = run == 0 ? "00" : "01";
            m.frame = i;
            m.T_world_lidar.translation() = Eigen::Vector3d(5.0 * i, run * 1.0, 0);
            if (run == 1 && second_reversed)
                m.T_world_lidar.linear() =
                    Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
            meta.push_back(m);
        }
    return meta;
}

TEST(TrainSampling, PositivesAndNegativesFollowPoses) {
    const auto meta = Route();
    PlaceGraph g(meta, TupleConfig{});
    // Frame 10 of run 00 (x = 50): positives in run 01 at x = 45, 50, 55 (< 10 m), none in its own
    // run.
    std::set<int> pos(g.Positives(10).begin(), g.Positives(10).end());
    EXPECT_EQ(pos, (std::set<int>{69, 70, 71}));
    EXPECT_TRUE(g.IsNegative(10, 10 + 11));   // 55 m
    EXPECT_FALSE(g.IsNegative(10, 10 + 10));  // 50 m is not beyond 50 m
    EXPECT_EQ(g.Anchors().size(), meta.size());
    // Opposite headings are never positives.
    const auto rev = Route(true);
    PlaceGraph gr(rev, TupleConfig{});
    EXPECT_TRUE(gr.Positives(10).empty());
    // Another dataset is another world: always negative.
    auto two = meta;
    two[70].dataset = 1;
    PlaceGraph g2(two, TupleConfig{});
    EXPECT_TRUE(g2.IsNegative(10, 70));
}

TEST(TrainSampling, BatchTuplesRespectTheDistanceRules) {
    const auto meta = Route();
    PlaceGraph g(meta, TupleConfig{});
    TrainConfig c;
    c.batches_per_epoch = 5;
    c.groups_per_batch = 6;
    BatchSampler sampler(g, c);
    std::mt19937_64 rng(1);
    const auto batches = sampler.Epoch(rng);
    ASSERT_EQ(batches.size(), 5u);
    for (const Batch& b : batches) {
        std::set<int> unique(b.samples.begin(), b.samples.end());
        EXPECT_EQ(unique.size(), b.samples.size());
        const auto tuples =
            sampler.FormTuples(b, torch::randn({(int64_t)b.samples.size(), 8}), rng);
        EXPECT_EQ(tuples.size(), b.groups.size());
        for (const Tuple& t : tuples) {
            const int a = b.samples[t.anchor];
            EXPECT_GE(t.positives.size(), 1u);
            EXPECT_LE(t.positives.size(), 2u);
            EXPECT_LE(t.negatives.size(), 18u);
            for (auto p : t.positives) EXPECT_LT(g.Distance(a, b.samples[p]), 10.0);
            for (auto n : t.negatives) {
                EXPECT_GT(g.Distance(a, b.samples[n]), 50.0);
                if (t.other >= 0) {
                    EXPECT_GT(g.Distance(b.samples[t.other], b.samples[n]), 50.0);
                }
            }
            if (t.other >= 0) {
                EXPECT_GT(g.Distance(a, b.samples[t.other]), 50.0);
                for (auto p : t.positives)
                    EXPECT_GT(g.Distance(b.samples[p], b.samples[t.other]), 50.0);
            }
        }
    }
}

TEST(TrainSampling, HardNegativesAreNearestFarPlaces) {
    const auto meta = Route();
    PlaceGraph g(meta, TupleConfig{});
    // Descriptors = x position / 100 plus a bump that makes frame 40 (x = 200) look like x = 50.
    torch::Tensor d = torch::zeros({(int64_t)meta.size(), 2});
    for (size_t i = 0; i < meta.size(); ++i)
        d[i][0] = meta[i].T_world_lidar.translation().x() / 100.0;
    d[40][0] = 0.5;
    d[40][1] = 0.001;
    const auto hard = MineHardNegatives(d, g, 3);
    ASSERT_EQ(hard[10].size(), 3u);
    EXPECT_EQ(hard[10][0], 40);  // the look-alike far place comes first
    for (int n : hard[10]) EXPECT_TRUE(g.IsNegative(10, n));
}

TEST(TrainSampling, RecallAtOneOnAHandExample) {
    const auto meta = Route();
    // Perfect descriptors (position) give recall 1; swapping two far places' descriptors in run 01
    // makes exactly those two queries of run 01 (and the two run-00 queries matched to them) miss.
    torch::Tensor d = torch::zeros({(int64_t)meta.size(), 2});
    for (size_t i = 0; i < meta.size(); ++i)
        d[i][0] = meta[i].T_world_lidar.translation().x() / 100.0;
    EXPECT_NEAR(CrossRunRecallAt1(d, meta, {}, 25.0).recall_at_1, 1.0, 1e-9);
    torch::Tensor s = d.clone();
    s[60 + 5] = d[60 + 40];
    s[60 + 40] = d[60 + 5];
    RecallResult r = CrossRunRecallAt1(s, meta, {{0, "01"}}, 25.0);
    EXPECT_EQ(r.pairs, 1);
    EXPECT_EQ(r.queries, 60);
    EXPECT_NEAR(r.recall_at_1, 58.0 / 60.0, 1e-9);
}

TEST(TrainAugment, CropKeepsEveryCellOnItsScenePoint) {
    PreparedSample s;
    s.image_rgb.create(32, 32, CV_8UC3);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) s.image_rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 8, y * 8, 100);
    s.elevation = cv::Mat::zeros(4, 4, CV_8UC1);
    for (int i = 0; i < 16; ++i) {
        s.grid_xy.push_back(-0.9f + 0.12f * i);
        s.grid_xy.push_back(0.5f - 0.05f * i);
        s.mask.push_back(1);
    }
    const cv::Mat original = s.image_rgb.clone();
    const PreparedSample c = CropSample(s, 4.0, 2.0, 24.0, 24.0);
    std::mt19937_64 rng(3);
    const PreparedSample jittered = Augment(s, AugmentConfig{}, rng);
    // The source (a cached sample in training) is never written to.
    EXPECT_EQ(cv::norm(original, s.image_rgb, cv::NORM_L1), 0.0);
    EXPECT_GT(cv::norm(original, jittered.image_rgb, cv::NORM_L1), 0.0);
    auto sample = [](const PreparedSample& p, int cell) {
        torch::Tensor img = torch::from_blob(p.image_rgb.data, {1, 32, 32, 3}, torch::kUInt8)
                                .permute({0, 3, 1, 2})
                                .to(torch::kFloat);
        torch::Tensor grid =
            torch::tensor({p.grid_xy[2 * cell], p.grid_xy[2 * cell + 1]}).view({1, 1, 1, 2});
        return net::ProjectToBev(img, grid, torch::ones({1, 1, 1, 1})).view({3});
    };
    int kept = 0;
    for (int cell = 0; cell < 16; ++cell) {
        const float gx = s.grid_xy[2 * cell], gy = s.grid_xy[2 * cell + 1];
        const double u = (gx + 1) * 16, v = (gy + 1) * 16;  // pixel-edge coordinates
        const bool inside = u >= 4 && u <= 28 && v >= 2 && v <= 26;
        EXPECT_EQ(c.mask[cell] == 1, inside) << cell;
        if (!inside) continue;
        ++kept;
        const torch::Tensor a = sample(s, cell), b = sample(c, cell);
        EXPECT_NEAR(a[0].item<float>(), b[0].item<float>(), 6.0f) << cell;  // x ramp
        EXPECT_NEAR(a[1].item<float>(), b[1].item<float>(), 6.0f) << cell;  // y ramp
    }
    EXPECT_GT(kept, 4);
}

TEST(TrainAugment, RotationTurnsCellsGridAndMaskTogether) {
    PreparedSample s;
    s.image_rgb = cv::Mat::zeros(8, 8, CV_8UC3);
    s.elevation.create(4, 4, CV_8UC1);
    for (int i = 0; i < 16; ++i) {
        s.elevation.data[i] = static_cast<uint8_t>(10 + i);
        s.grid_xy.push_back(0.01f * i);
        s.grid_xy.push_back(-0.01f * i);
        s.mask.push_back(i % 3 == 0 ? 0 : 1);
    }
    const cv::Mat original = s.elevation.clone();
    const PreparedSample same = RotateStructure(s, 0.0);
    EXPECT_EQ(cv::norm(same.elevation, s.elevation, cv::NORM_L1), 0.0);
    EXPECT_EQ(same.grid_xy, s.grid_xy);
    // Half a turn about the centre: cell (r, c) shows what cell (3 - r, 3 - c) showed.
    const PreparedSample half = RotateStructure(s, M_PI);
    for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) {
            const int o = r * 4 + c, i = (3 - r) * 4 + (3 - c);
            EXPECT_EQ(half.elevation.at<uint8_t>(r, c), s.elevation.data[i]) << r << "," << c;
            EXPECT_EQ(half.mask[o], s.mask[i]);
            EXPECT_EQ(half.grid_xy[2 * o], s.grid_xy[2 * i]);
            EXPECT_EQ(half.grid_xy[2 * o + 1], s.grid_xy[2 * i + 1]);
        }
    }
    // A quarter turn moves the corner cell (0, 0) to a neighbouring corner, never in place.
    const PreparedSample quarter = RotateStructure(s, M_PI / 2);
    const uint8_t corner = s.elevation.at<uint8_t>(0, 0);
    EXPECT_NE(quarter.elevation.at<uint8_t>(0, 0), corner);
    EXPECT_TRUE(quarter.elevation.at<uint8_t>(0, 3) == corner ||
                quarter.elevation.at<uint8_t>(3, 0) == corner);
    // An eighth of a turn pushes the corners out of the window: empty and masked.
    const PreparedSample eighth = RotateStructure(s, M_PI / 4);
    EXPECT_EQ(eighth.elevation.at<uint8_t>(0, 0), 0);
    EXPECT_EQ(eighth.mask[0], 0);
    // The source (a cached sample in training) is never written to.
    EXPECT_EQ(cv::norm(original, s.elevation, cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace coral::train
