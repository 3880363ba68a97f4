// Training YAML: the keys this preset depends on parse, and bad values are refused by name.
#include <gtest/gtest.h>

#include <string>

#include "tools/train/TrainYaml.hpp"

namespace coral::train {
namespace {

std::string Config(const std::string& image, const std::string& training) {
    return "model: {preset: lite}\nelevation:\n  image: " + image + "\ntraining:\n" + training;
}

std::string ErrorOf(const std::string& text) {
    Result<TrainConfig> c = TrainConfigFromYamlText(text);
    return c.ok() ? "" : c.status().message();
}

TEST(TrainYaml, ModelRecordsTheElevationWindow) {
    Result<TrainConfig> c = TrainConfigFromYamlText(
        Config("{rows: 80, cols: 80, cell_size_m: 0.4, forward: false}",
               "  loss: {distance: squared}\n  augment: {yaw_deg: 180}\n  select_on: same\n"));
    ASSERT_TRUE(c.ok()) << c.status().message();
    EXPECT_DOUBLE_EQ(c->model.elevation_cell_size_m, 0.4);
    EXPECT_FALSE(c->model.elevation_forward);
    EXPECT_EQ(c->loss.distance, "squared");
    EXPECT_DOUBLE_EQ(c->augment.yaw_deg, 180.0);
    EXPECT_EQ(c->select_on, "same");
    // Defaults: plain distances, no rotation, selection over all pairs.
    Result<TrainConfig> d = TrainConfigFromYamlText(Config("{rows: 80, cols: 80}", "  seed: 1\n"));
    ASSERT_TRUE(d.ok()) << d.status().message();
    EXPECT_EQ(d->loss.distance, "euclidean");
    EXPECT_EQ(d->augment.yaw_deg, 0.0);
    EXPECT_EQ(d->select_on, "all");
    EXPECT_TRUE(d->model.elevation_forward);
}

TEST(TrainYaml, BadValuesAreRefusedByName) {
    const std::string centred = "{rows: 80, cols: 80, forward: false}";
    EXPECT_NE(ErrorOf(Config(centred, "  loss: {distance: cosine}\n")).find("loss.distance"),
              std::string::npos);
    EXPECT_NE(ErrorOf(Config(centred, "  augment: {yaw_deg: 200}\n")).find("yaw_deg"),
              std::string::npos);
    EXPECT_NE(ErrorOf(Config(centred, "  augment: {yaw_deg: -1}\n")).find("yaw_deg"),
              std::string::npos);
    EXPECT_NE(ErrorOf(Config(centred, "  select_on: reverse\n")).find("select_on"),
              std::string::npos);
    // A window ahead of the robot cannot turn about it.
    EXPECT_NE(ErrorOf(Config("{rows: 80, cols: 80, forward: true}", "  augment: {yaw_deg: 30}\n"))
                  .find("robot-centred"),
              std::string::npos);
    const std::string pooled =
        "model: {preset: lite, structural_turns: 2}\nelevation:\n  image: {rows: 80, cols: 80, "
        "forward: F}\ntraining: {seed: 1}\n";
    auto with = [&pooled](const char* forward) {
        std::string t = pooled;
        t.replace(t.find("F}"), 1, forward);
        return t;
    };
    EXPECT_NE(ErrorOf(with("true")).find("structural_turns"), std::string::npos);
    Result<TrainConfig> ok = TrainConfigFromYamlText(with("false"));
    ASSERT_TRUE(ok.ok()) << ok.status().message();
    EXPECT_EQ(ok->model.structural_turns, 2);
}

}  // namespace
}  // namespace coral::train
