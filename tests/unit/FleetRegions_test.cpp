// Fleet scale-out pieces without DDS (docs/fleet.md): region selection from a pose, the region
// table's validation and YAML, the merge of several servers' replies, and dds.partitions.
#include <gtest/gtest.h>

#include "client/Client.hpp"
#include "client/Regions.hpp"
#include "server/ConfigReport.hpp"
#include "server/ServerConfig.hpp"
#include "tests/unit/TempYaml.hpp"

namespace coral {
namespace {

using Names = std::vector<std::string>;

RegionTable WestEast(double margin_m) {
    RegionTable t;
    t.margin_m = margin_m;
    t.regions.push_back({"west", {-100, -50}, {0, 50}});
    t.regions.push_back({"east", {0, -50}, {100, 50}});
    return t;
}

TEST(FleetRegions, SelectsTheRegionsAPoseIsInOrNear) {
    const RegionTable t = WestEast(5.0);
    EXPECT_EQ(SelectPartitions(t, {}, {-20, 0}), Names({"west"}));
    EXPECT_EQ(SelectPartitions(t, {}, {20, 0}), Names({"east"}));
    // Within the margin of the border: both, sorted.
    EXPECT_EQ(SelectPartitions(t, {}, {-4, 0}), Names({"east", "west"}));
    EXPECT_EQ(SelectPartitions(t, {}, {4.9, 10}), Names({"east", "west"}));
    EXPECT_EQ(SelectPartitions(t, {}, {5.1, 10}), Names({"east"}));
    // Just outside the table, within the margin: that region; far off it: every region.
    EXPECT_EQ(SelectPartitions(t, {}, {50, 54}), Names({"east"}));
    EXPECT_EQ(SelectPartitions(t, {}, {50, 60}), Names({"east", "west"}));
    // Fixed partitions are always there.
    EXPECT_EQ(SelectPartitions(t, {"all"}, {-20, 0}), Names({"all", "west"}));
    EXPECT_EQ(AllPartitions(t, {"all", "west"}), Names({"all", "east", "west"}));
    // No table: the fixed list alone (empty = the default partition).
    EXPECT_EQ(SelectPartitions({}, {"b", "a"}, {0, 0}), Names({"a", "b"}));
    EXPECT_TRUE(SelectPartitions({}, {}, {0, 0}).empty());
}

TEST(FleetRegions, RejectsBadTablesNamingTheField) {
    auto message = [](const RegionTable& t) { return ValidateRegionTable(t).message(); };
    EXPECT_TRUE(ValidateRegionTable(WestEast(0)).ok());
    RegionTable t = WestEast(1);
    t.regions[1].max_xy = {-1, 50};
    EXPECT_NE(message(t).find("regions[1].max_xy"), std::string::npos) << message(t);
    t = WestEast(1);
    t.regions[0].partition = "we*";
    EXPECT_NE(message(t).find("regions[0].partition"), std::string::npos) << message(t);
    t.regions[0].partition = "";
    EXPECT_NE(message(t).find("regions[0].partition"), std::string::npos) << message(t);
    t = WestEast(-1);
    EXPECT_NE(message(t).find("margin_m"), std::string::npos) << message(t);
    t = WestEast(1);
    t.regions[0].min_xy.x() = std::nan("");
    EXPECT_NE(message(t).find("regions[0].min_xy"), std::string::npos) << message(t);
    // A client refuses such a table at construction.
    ClientConfig cc;
    cc.domain = 9;
    cc.regions = t;
    EXPECT_THROW(Client client(cc), std::runtime_error);
}

TEST(FleetRegions, ReadsTheYamlTableAndNamesBadFields) {
    auto table = LoadRegionTable(testing::WriteTempYaml("coral_regions", R"(
margin_m: 7.5
regions:
  - {partition: west, min_xy: [-100, -50], max_xy: [0, 50]}
  - {partition: east, min_xy: [0, -50], max_xy: [100, 50]}
)"));
    ASSERT_TRUE(table.ok()) << table.status().ToString();
    EXPECT_DOUBLE_EQ(table->margin_m, 7.5);
    ASSERT_EQ(table->regions.size(), 2u);
    EXPECT_EQ(table->regions[1].partition, "east");
    EXPECT_EQ(table->regions[1].max_xy, Eigen::Vector2d(100, 50));

    const std::vector<std::pair<std::string, std::string>> bad = {
        {"regions: [{partition: w, min_xy: [0, 0], max_xy: [1]}]", "regions[0].max_xy"},
        {"regions: [{partition: w, min_xy: [0, 0], max_xy: [1, 1], colour: red}]",
         "regions[0]: unknown key 'colour'"},
        {"regions: [{min_xy: [0, 0], max_xy: [1, 1]}]", "regions[0].partition: missing"},
        {"regions: [{partition: w, min_xy: [0, 0], max_xy: [1, 1]},\n"
         "          {partition: e, min_xy: [5, 0], max_xy: [1, 1]}]",
         "regions[1].max_xy"},
        {"margin: 3\nregions: []", "unknown key 'margin'"},
        {"margin_m: 3", "regions:"},
        {"margin_m: -3\nregions: [{partition: w, min_xy: [0, 0], max_xy: [1, 1]}]", "margin_m"},
    };
    for (const auto& [text, field] : bad) {
        auto r = LoadRegionTable(testing::WriteTempYaml("coral_regions", text));
        ASSERT_FALSE(r.ok()) << text;
        EXPECT_EQ(r.status().code(), StatusCode::kBadInput) << text;
        EXPECT_NE(r.status().message().find(field), std::string::npos)
            << text << " -> " << r.status().message();
    }
    EXPECT_EQ(LoadRegionTable("/nonexistent/regions.yaml").status().code(), StatusCode::kNotFound);
}

RecognizeResult Reply(const std::string& server, std::vector<std::pair<float, bool>> matches,
                      Status status = Status::Ok()) {
    RecognizeResult r;
    r.replied = true;
    r.status = status;
    r.servers = {server};
    r.request_id = 7;
    int id = 0;
    for (auto [distance, verified] : matches) {
        PlaceMatchResult m;
        m.place_id = id++;
        m.distance = distance;
        m.verified = verified;
        m.server_id = server;
        r.matches.push_back(m);
    }
    return r;
}

TEST(FleetRegions, MergesTopKByVerifiedThenDistance) {
    auto merged = MergeReplies({Reply("west", {{0.2f, false}, {0.5f, false}, {0.9f, false}}),
                                Reply("east", {{0.1f, false}, {0.3f, false}, {0.4f, false}})},
                               4);
    EXPECT_TRUE(merged.status.ok());
    EXPECT_TRUE(merged.replied);
    EXPECT_EQ(merged.request_id, 7u);
    EXPECT_EQ(merged.servers, Names({"west", "east"}));
    ASSERT_EQ(merged.matches.size(), 4u);
    const std::vector<float> want = {0.1f, 0.2f, 0.3f, 0.4f};
    const Names from = {"east", "west", "east", "east"};
    for (size_t i = 0; i < 4; ++i) {
        EXPECT_FLOAT_EQ(merged.matches[i].distance, want[i]);
        EXPECT_EQ(merged.matches[i].server_id, from[i]);
    }
    // A verified match leads whatever its distance (the servers' own ranking rule).
    merged = MergeReplies(
        {Reply("west", {{0.6f, true}, {0.2f, false}}), Reply("east", {{0.1f, false}})}, 2);
    ASSERT_EQ(merged.matches.size(), 2u);
    EXPECT_TRUE(merged.matches[0].verified);
    EXPECT_EQ(merged.matches[1].server_id, "east");
}

TEST(FleetRegions, MergeKeepsTheOkRepliesAndReportsFailures) {
    auto merged = MergeReplies(
        {Reply("west", {}, Status::NotReady("no scans")), Reply("east", {{0.3f, false}})}, 5);
    EXPECT_TRUE(merged.status.ok());
    ASSERT_EQ(merged.matches.size(), 1u);
    EXPECT_EQ(merged.matches[0].server_id, "east");
    merged = MergeReplies(
        {Reply("west", {}, Status::NotReady("no scans")), Reply("east", {}, Status::NoMap("x"))},
        5);
    EXPECT_EQ(merged.status.code(), StatusCode::kNotReady);
    EXPECT_TRUE(merged.matches.empty());
    merged = MergeReplies({}, 5);
    EXPECT_EQ(merged.status.code(), StatusCode::kTimeout);
    EXPECT_FALSE(merged.replied);
}

TEST(FleetRegions, ServerReadsAndChecksPartitions) {
    auto c = server::LoadServerConfig(testing::WriteTempYaml(
        "coral_fleet_cfg", "model: m.pt\ndds: {partitions: [west, north]}\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->partitions, Names({"west", "north"}));
    // --check-config prints the key, and what it prints reads back.
    const std::string yaml = server::ServerConfigToYaml(*c);
    EXPECT_NE(yaml.find("partitions: [west, north]"), std::string::npos) << yaml;
    auto back = server::LoadServerConfig(testing::WriteTempYaml("coral_fleet_cfg", yaml));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->partitions, c->partitions);
    c = server::LoadServerConfig(testing::WriteTempYaml("coral_fleet_cfg", "model: m.pt\n"));
    ASSERT_TRUE(c.ok());
    EXPECT_TRUE(c->partitions.empty());
    c = server::LoadServerConfig(
        testing::WriteTempYaml("coral_fleet_cfg", "model: m.pt\ndds: {partitions: [\"w*\"]}\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    const Status valid = server::ValidateServerConfig(*c);
    ASSERT_FALSE(valid.ok());
    EXPECT_NE(valid.message().find("dds.partitions"), std::string::npos) << valid.message();
}

}  // namespace
}  // namespace coral
