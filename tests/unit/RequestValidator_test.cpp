// Request fields the server refuses with BAD_INPUT, and the map path policy (DENIED outside the
// allowed folders, symlinks and ".." resolved).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "server/MapPathPolicy.hpp"
#include "server/RequestValidator.hpp"

namespace coral::server {
namespace {

namespace fs = std::filesystem;

coral::msg::RecognizeRequest GoodRequest() {
    coral::msg::RecognizeRequest r;
    r.client_id("host-1-0");
    r.robot_id("r1");
    r.request_id(7);
    r.k(5);
    r.deadline_ms(1000);
    return r;
}

TEST(RequestValidator, AcceptsAGoodRequest) {
    EXPECT_TRUE(ValidateRecognizeRequest(GoodRequest(), 60000).ok());
}

TEST(RequestValidator, RefusesBadFields) {
    auto r = GoodRequest();
    r.k(0);
    EXPECT_EQ(ValidateRecognizeRequest(r, 60000).code(), StatusCode::kBadInput);
    r = GoodRequest();
    r.k(101);
    EXPECT_NE(ValidateRecognizeRequest(r, 60000).message().find("k = 101"), std::string::npos);
    r = GoodRequest();
    r.robot_id("");
    EXPECT_EQ(ValidateRecognizeRequest(r, 60000).code(), StatusCode::kBadInput);
    r = GoodRequest();
    r.robot_id("a b");
    EXPECT_EQ(ValidateRecognizeRequest(r, 60000).code(), StatusCode::kBadInput);
    r = GoodRequest();
    r.robot_id(std::string(200, 'x'));
    EXPECT_EQ(ValidateRecognizeRequest(r, 60000).code(), StatusCode::kBadInput);
    r = GoodRequest();
    r.deadline_ms(70000);
    EXPECT_EQ(ValidateRecognizeRequest(r, 60000).code(), StatusCode::kBadInput);
    r = GoodRequest();
    r.min_scan_stamp().nanosec(2000000000u);
    EXPECT_EQ(ValidateRecognizeRequest(r, 60000).code(), StatusCode::kBadInput);
}

TEST(RequestValidator, MapRequests) {
    coral::msg::MapRequest m;
    m.client_id("c");
    m.op(coral::msg::MAP_INFO);
    EXPECT_TRUE(ValidateMapRequest(m).ok());
    m.op(coral::msg::MAP_LOAD);
    EXPECT_EQ(ValidateMapRequest(m).code(), StatusCode::kBadInput);  // no path
    m.path("maps/a.map");
    EXPECT_TRUE(ValidateMapRequest(m).ok());
    m.op(coral::msg::MAP_ADD_CURRENT);
    EXPECT_EQ(ValidateMapRequest(m).code(), StatusCode::kBadInput);  // no robot
}

TEST(RequestValidator, Covariance) {
    std::array<double, 36> c{};
    for (int i = 0; i < 6; ++i) c[i * 6 + i] = 0.01;
    EXPECT_TRUE(ValidateCovariance(c).ok());
    c[1] = 0.5;
    EXPECT_FALSE(ValidateCovariance(c).ok());  // not symmetric
    c[1] = 0;
    c[7] = -1;
    EXPECT_FALSE(ValidateCovariance(c).ok());
}

class MapPathPolicyTest : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = fs::temp_directory_path() / ("coral_paths_" + std::to_string(::getpid()));
        fs::create_directories(root_ / "maps");
        fs::create_directories(root_ / "other");
        std::ofstream(root_ / "maps" / "a.map") << "x";
        std::ofstream(root_ / "other" / "b.map") << "x";
        fs::create_symlink(root_ / "other" / "b.map", root_ / "maps" / "link.map");
    }
    void TearDown() override { fs::remove_all(root_); }
    fs::path root_;
};

TEST_F(MapPathPolicyTest, AllowsOnlyInsideTheFolders) {
    MapPathPolicy policy({(root_ / "maps").string()});
    EXPECT_TRUE(policy.Resolve((root_ / "maps" / "a.map").string(), true).ok());
    EXPECT_EQ(policy.Resolve((root_ / "other" / "b.map").string(), true).status().code(),
              StatusCode::kDenied);
    EXPECT_EQ(
        policy.Resolve((root_ / "maps" / ".." / "other" / "b.map").string(), true).status().code(),
        StatusCode::kDenied);
    EXPECT_EQ(policy.Resolve((root_ / "maps" / "link.map").string(), true).status().code(),
              StatusCode::kDenied);
    EXPECT_EQ(policy.Resolve((root_ / "maps" / "missing.map").string(), true).status().code(),
              StatusCode::kNotFound);
    EXPECT_TRUE(policy.Resolve((root_ / "maps" / "new.map").string(), false).ok());
    EXPECT_EQ(
        policy.Resolve((root_ / "maps" / "nodir" / "new.map").string(), false).status().code(),
        StatusCode::kNotFound);
    // A folder whose name merely starts like the allowed one is outside.
    fs::create_directories(root_ / "maps2");
    std::ofstream(root_ / "maps2" / "c.map") << "x";
    EXPECT_EQ(policy.Resolve((root_ / "maps2" / "c.map").string(), true).status().code(),
              StatusCode::kDenied);
}

TEST_F(MapPathPolicyTest, NoFoldersDeniesEverything) {
    MapPathPolicy policy({});
    EXPECT_EQ(policy.Resolve((root_ / "maps" / "a.map").string(), true).status().code(),
              StatusCode::kDenied);
}

}  // namespace
}  // namespace coral::server
