// ElevationYaml: keys map to config fields; unknown keys and bad values name the key.
#include "common/elevation/ElevationYaml.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>

namespace coral {
namespace {

TEST(ElevationYaml, ParsesEveryKindOfValue) {
    const YAML::Node n = YAML::Load(R"(
map: {cell_size_m: 0.4, size_cells: 300, mahalanobis_gate: 3, ray_tracing: false,
      on_pose_jump: reject, ray_azimuth_bins: 2048}
image: {rows: 64, cols: 48, forward: false, min_height_m: -3, max_height_m: 4}
)");
    auto cfg = ObservationConfigFromYaml(n);
    ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
    EXPECT_DOUBLE_EQ(cfg->map.cell_size_m, 0.4);
    EXPECT_EQ(cfg->map.size_cells, 300);
    EXPECT_DOUBLE_EQ(cfg->map.mahalanobis_gate, 3.0);
    EXPECT_FALSE(cfg->map.ray_tracing);
    EXPECT_EQ(cfg->map.on_pose_jump, JumpPolicy::kReject);
    EXPECT_EQ(cfg->map.ray_azimuth_bins, 2048);
    EXPECT_DOUBLE_EQ(cfg->map.sensor_min_radius_m, 0.018);  // default kept
    EXPECT_EQ(cfg->image.rows, 64);
    EXPECT_EQ(cfg->image.cols, 48);
    EXPECT_FALSE(cfg->image.forward);
    EXPECT_DOUBLE_EQ(cfg->image.max_height_m, 4.0);
}

TEST(ElevationYaml, MapWithoutASizeHoldsTheWindow) {
    auto cfg = ObservationConfigFromYaml(YAML::Load("image: {cell_size_m: 1.0, forward: false}"));
    ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
    EXPECT_EQ(cfg->map.size_cells, 230);  // 80 m window: the default 200 would be too small
    cfg = ObservationConfigFromYaml(YAML::Load("image: {forward: false}"));
    ASSERT_TRUE(cfg.ok());
    EXPECT_EQ(cfg->map.size_cells, 200);  // the default already holds it
}

TEST(ElevationYaml, ErrorsNameTheKey) {
    auto err = [](const std::string& text) {
        auto r = ObservationConfigFromYaml(YAML::Load(text));
        EXPECT_FALSE(r.ok()) << text;
        return r.ok() ? std::string() : r.status().message();
    };
    EXPECT_NE(err("map: {cell_size: 0.5}").find("elevation.map: unknown key 'cell_size'"),
              std::string::npos);
    EXPECT_NE(err("map: {size_cells: many}")
                  .find("elevation.map.size_cells: expected an integer, got 'many'"),
              std::string::npos);
    EXPECT_NE(err("map: {size_cells: 2.5}").find("size_cells"), std::string::npos);
    EXPECT_NE(
        err("image: {forward: maybe}").find("elevation.image.forward: expected true or false"),
        std::string::npos);
    EXPECT_NE(err("map: {on_pose_jump: ignore}").find("expected reset or reject"),
              std::string::npos);
    EXPECT_NE(err("map: {cell_size_m: -1}").find("cell_size_m must be > 0"), std::string::npos);
    EXPECT_NE(err("camera: {}").find("unknown key 'camera'"), std::string::npos);
    EXPECT_NE(err("map: [1, 2]").find("expected a mapping"), std::string::npos);
    EXPECT_NE(err("map: {size_cells: 100}").find("raise map.size_cells"), std::string::npos);
    // An explicit map size too small for a wide window is refused, not silently grown.
    EXPECT_NE(err("map: {size_cells: 200}\nimage: {cell_size_m: 1.0, forward: false}")
                  .find("at least 230"),
              std::string::npos);
}

TEST(ElevationYaml, LoadsFromAFile) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("coral_elev_" + std::to_string(::getpid()) + ".yaml");
    std::ofstream(path) << "server: {port: 1}\nelevation:\n  map:\n    size_cells: 256\n";
    auto cfg = LoadObservationConfig(path.string());
    ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
    EXPECT_EQ(cfg->map.size_cells, 256);
    std::ofstream(path) << "elevation:\n  map: {size_cells: [}\n";
    EXPECT_EQ(LoadObservationConfig(path.string()).status().code(), StatusCode::kBadInput);
    std::filesystem::remove(path);
    EXPECT_EQ(LoadObservationConfig(path.string()).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace coral
