// End to end on a tiny simulated dataset: samples built with the server's ObservationBuilder and
// cached, a few training steps lower the loss, same seed = same run, checkpoints round trip.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/net/ModelFile.hpp"
#include "common/net/NetYaml.hpp"
#include "tests/unit/NetTestUtil.hpp"
#include "tools/sim/SimDataset.hpp"
#include "tools/train/Checkpoint.hpp"
#include "tools/train/TrainLoop.hpp"
#include "tools/train/Trainer.hpp"

namespace coral::train {
namespace {
namespace fs = std::filesystem;

class TrainStepsTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        at::set_num_threads(1);  // as RunTraining does with training.threads = 1: exact repeats
        dir_ = new fs::path(fs::temp_directory_path() /
                            ("coral_trainsteps_" + std::to_string(::getpid())));
        sim::SimOptions o = sim::SmallTestOptions();
        o.conditions.clear();
        for (const char* name : {"overcast", "night", "snow"})
            o.conditions.push_back(sim::ParseCondition(name).value());
        o.trajectory.frame_spacing_m = 6.0;
        o.trajectory.frames = 30;  // about 180 m: far frames exist for negatives
        ASSERT_TRUE(sim::WriteSimDataset(o, (*dir_ / "ds").string()).ok());
    }
    static void TearDownTestSuite() {
        fs::remove_all(*dir_);
        delete dir_;
    }
    static TrainConfig Config() {
        TrainConfig c;
        c.model = test::TinyNetConfig();
        c.observation.image.rows = c.model.elevation_rows;
        c.observation.image.cols = c.model.elevation_cols;
        c.observation.image.cell_size_m = 1.25;
        c.threads = 1;
        c.batches_per_epoch = 4;
        c.groups_per_batch = 4;
        c.stage1_epochs = 1;
        c.learning_rate = 3e-3;
        c.augment.enabled = false;
        return c;
    }
    static fs::path* dir_;
};
fs::path* TrainStepsTest::dir_ = nullptr;

TEST_F(TrainStepsTest, SamplesAreCachedAndReloadedIdentically) {
    const TrainConfig c = Config();
    const std::string cache = (*dir_ / "cache").string();
    Result<SampleSet> a = LoadOrBuildSamples({(*dir_ / "ds").string(), 0, {}}, c, cache, false);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    EXPECT_EQ(a->size(), 90u);
    EXPECT_FALSE(fs::is_empty(cache));
    Result<SampleSet> b = LoadOrBuildSamples({(*dir_ / "ds").string(), 0, {}}, c, cache, false);
    ASSERT_TRUE(b.ok());
    ASSERT_EQ(b->size(), a->size());
    for (size_t i = 0; i < a->size(); i += 17) {
        EXPECT_EQ(a->meta[i].frame, b->meta[i].frame);
        EXPECT_EQ(cv::norm(a->samples[i].elevation, b->samples[i].elevation, cv::NORM_L1), 0.0);
        EXPECT_EQ(a->samples[i].grid_xy, b->samples[i].grid_xy);
        EXPECT_TRUE(a->meta[i].T_world_lidar.isApprox(b->meta[i].T_world_lidar));
    }
    // The elevation images carry structure and cells project into the camera.
    int valid = 0;
    for (uint8_t m : a->samples[20].mask) valid += m;
    EXPECT_GT(valid, 10);
    EXPECT_GT(cv::countNonZero(a->samples[20].elevation), 100);
}

TEST_F(TrainStepsTest, TrainingLowersTheLossAndIsReproducible) {
    const TrainConfig c = Config();
    Result<SampleSet> s =
        LoadOrBuildSamples({(*dir_ / "ds").string(), 0, {}}, c, (*dir_ / "cache").string(), false);
    ASSERT_TRUE(s.ok());
    Trainer t(c, s.value(), SampleSet{}, false);
    ASSERT_GT(t.graph().Anchors().size(), 20u);
    std::mt19937_64 rng(5);
    const std::vector<Batch> fixed = t.sampler().Epoch(rng);
    auto loss = [&](Trainer& trainer) {
        std::mt19937_64 r(6);
        double sum = 0;
        for (const Batch& b : fixed) sum += trainer.BatchLoss(b, r, false);
        return sum / fixed.size();
    };
    const double before = loss(t);
    double first = 0;
    for (int epoch = 0; epoch < 4; ++epoch) {
        t.Refresh(epoch);
        const EpochStats st = t.TrainEpoch(epoch, nullptr);
        if (epoch == 0) first = st.loss;
        EXPECT_GT(st.tuples, 0);
    }
    const double after = loss(t);
    EXPECT_LT(after, before) << "before " << before << " after " << after;
    EXPECT_GT(before, 0.0);

    // Same seed, same first epoch.
    Trainer again(c, s.value(), SampleSet{}, false);
    again.Refresh(0);
    EXPECT_DOUBLE_EQ(again.TrainEpoch(0, nullptr).loss, first);

    // Checkpoint round trip; a different model config is refused.
    const std::string ckpt = (*dir_ / "model.ckpt").string();
    TrainState st;
    st.epochs_done = 4;
    st.best_recall_at_1 = 0.5;
    ASSERT_TRUE(SaveCheckpoint(ckpt, t, st).ok());
    Trainer resumed(c, s.value(), SampleSet{}, false);
    TrainState back;
    ASSERT_TRUE(LoadCheckpoint(ckpt, resumed, back).ok());
    EXPECT_EQ(back.epochs_done, 4);
    EXPECT_NEAR(loss(resumed), after, 1e-4);
    TrainConfig other = c;
    other.model.netvlad_clusters = 8;
    Trainer wrong(other, s.value(), SampleSet{}, false);
    Status refused = LoadCheckpoint(ckpt, wrong, back);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.message().find("different model config"), std::string::npos);

    // --init: a fresh trainer takes a model file's weights (and only with the same config).
    const std::string model = (*dir_ / "init.coral").string();
    ModelInfo info = net::MakeModelInfo(c.model);
    ASSERT_TRUE(net::SaveModelFile(model, t.net(), info).ok());
    Trainer fresh(c, s.value(), SampleSet{}, false);
    EXPECT_GT(std::abs(loss(fresh) - after), 1e-3);
    Result<InitialWeights> taken = LoadInitialWeights(model, fresh);
    ASSERT_TRUE(taken.ok());
    EXPECT_EQ(taken->copied, taken->total);
    EXPECT_NEAR(loss(fresh), after, 1e-4);
    // Another variant takes the streams it shares (vis-only: the visual stream, not NetVLAD's
    // clusters over the fused channels nor the structural stream it lacks).
    TrainConfig vis = c;
    vis.model.variant = FusionVariant::kVisOnly;
    Trainer vis_only(vis, s.value(), SampleSet{}, false);
    Result<InitialWeights> shared = LoadInitialWeights(model, vis_only);
    ASSERT_TRUE(shared.ok()) << shared.status().message();
    EXPECT_GT(shared->copied, 0u);
    auto fused_params = t.net()->named_parameters(true);
    for (const auto& p : vis_only.net()->named_parameters(true)) {
        if (p.key().rfind("visual.", 0) != 0) continue;
        EXPECT_TRUE(torch::equal(p.value(), fused_params[p.key()])) << p.key();
    }
    // ele-only: the fused structural stream's wider (concatenated) convolutions are left out.
    TrainConfig ele = c;
    ele.model.variant = FusionVariant::kEleOnly;
    Trainer ele_only(ele, s.value(), SampleSet{}, false);
    Result<InitialWeights> part = LoadInitialWeights(model, ele_only);
    ASSERT_TRUE(part.ok()) << part.status().message();
    EXPECT_GT(part->copied, 0u);
    EXPECT_LT(part->copied, part->total);
    Status init_refused = LoadInitialWeights(model, wrong).status();
    ASSERT_FALSE(init_refused.ok());
    EXPECT_NE(init_refused.message().find("different model config"), std::string::npos);
    EXPECT_FALSE(LoadInitialWeights((*dir_ / "missing.coral").string(), fresh).ok());
    TrainOptions both;
    both.datasets = {(*dir_ / "ds").string()};
    both.out = (*dir_ / "both.coral").string();
    both.resume = true;
    both.init_from = model;
    Result<TrainSummary> refused_both = RunTraining(c, both);
    ASSERT_FALSE(refused_both.ok());
    EXPECT_NE(refused_both.status().message().find("exclude each other"), std::string::npos);
}

}  // namespace
}  // namespace coral::train
