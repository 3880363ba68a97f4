// Recall metrics and protocols against hand-computed examples.
#include <gtest/gtest.h>

#include "common/eval/Protocol.hpp"
#include "common/eval/Recall.hpp"

using namespace coral;

namespace {

std::vector<Match> Ranked(std::initializer_list<int> places) {
    std::vector<Match> m;
    float d = 0.1f;
    for (int p : places) m.push_back({p, d += 0.1f});
    return m;
}

TEST(Recall, OnePercentN) {
    EXPECT_EQ(OnePercentN(4), 1);
    EXPECT_EQ(OnePercentN(149), 1);
    EXPECT_EQ(OnePercentN(150), 2);
    EXPECT_EQ(OnePercentN(1000), 10);
}

// db at x = 0, 100, 200, 300 (y = 0), radius 25 m.
//  q0 (5, 0):    ranked 1, 0, 2    -> first true place at rank 2
//  q1 (198, 0):  ranked 2, 0       -> rank 1
//  q2 (1000, 0): no place within 25 m -> skipped
//  q3 (300, 20): ranked 0, 1, 2, 3 -> rank 4
// recall@1 = 1/3, @2 = @3 = 2/3, @4.. = 1; 1% of 4 places -> N = 1 -> recall@1% = 1/3.
TEST(Recall, HandComputedExample) {
    const std::vector<Eigen::Vector2d> db = {{0, 0}, {100, 0}, {200, 0}, {300, 0}};
    const std::vector<Eigen::Vector2d> q = {{5, 0}, {198, 0}, {1000, 0}, {300, 20}};
    const std::vector<std::vector<Match>> ranked = {Ranked({1, 0, 2}), Ranked({2, 0}),
                                                    Ranked({0, 1}), Ranked({0, 1, 2, 3})};
    std::vector<OpenSetSample> open_set;
    const RecallResult r = ComputeRecall(db, q, ranked, RecallConfig{}, &open_set);
    EXPECT_EQ(r.num_queries, 3);
    EXPECT_EQ(r.num_skipped, 1);
    ASSERT_EQ(r.recall_at_n.size(), 25u);
    EXPECT_DOUBLE_EQ(r.recall_at_n[0], 1.0 / 3);
    EXPECT_DOUBLE_EQ(r.recall_at_n[1], 2.0 / 3);
    EXPECT_DOUBLE_EQ(r.recall_at_n[2], 2.0 / 3);
    EXPECT_DOUBLE_EQ(r.recall_at_n[3], 1.0);
    EXPECT_DOUBLE_EQ(r.recall_at_n[24], 1.0);
    EXPECT_EQ(r.one_percent_n, 1);
    EXPECT_DOUBLE_EQ(r.recall_at_1pct, 1.0 / 3);
    ASSERT_EQ(open_set.size(), 4u);
    EXPECT_FALSE(open_set[0].top1_correct);
    EXPECT_TRUE(open_set[1].top1_correct);
    EXPECT_FALSE(open_set[2].has_positive);
    EXPECT_TRUE(open_set[3].has_positive);

    // A 10 m radius: q3 (20 m from the nearest place) is skipped too.
    RecallConfig tight;
    tight.positive_radius_m = 10;
    tight.max_n = 3;
    const RecallResult t = ComputeRecall(db, q, ranked, tight);
    EXPECT_EQ(t.num_queries, 2);
    EXPECT_EQ(t.recall_at_n.size(), 3u);
    EXPECT_DOUBLE_EQ(t.recall_at_n[0], 0.5);
    EXPECT_DOUBLE_EQ(t.recall_at_n[1], 1.0);
}

TEST(Recall, RecallAtOnePercentUsesRoundedN) {
    // 300 places on a line 10 m apart -> N = 3 for recall@1%.
    std::vector<Eigen::Vector2d> db;
    for (int i = 0; i < 300; ++i) db.push_back({i * 100.0, 0});
    const std::vector<Eigen::Vector2d> q = {{0, 0}, {100, 0}};
    // q0's true place (0) is 3rd, q1's (1) is 4th.
    const std::vector<std::vector<Match>> ranked = {Ranked({5, 6, 0, 7}), Ranked({5, 6, 7, 1})};
    const RecallResult r = ComputeRecall(db, q, ranked, RecallConfig{});
    EXPECT_EQ(r.one_percent_n, 3);
    EXPECT_DOUBLE_EQ(r.recall_at_1pct, 0.5);
    EXPECT_DOUBLE_EQ(r.recall_at_n[2], 0.5);
    EXPECT_DOUBLE_EQ(r.recall_at_n[3], 1.0);
}

TEST(Recall, MeanWeighsPairsEquallyAndSkipsEmptyOnes) {
    RecallResult a, b, empty;
    a.recall_at_n = {0.5, 1.0};
    a.recall_at_1pct = 0.5;
    a.num_queries = 2;
    a.db_size = 100;
    b.recall_at_n = {1.0, 1.0};
    b.recall_at_1pct = 1.0;
    b.num_queries = 10;
    b.db_size = 300;
    empty.recall_at_n = {0.0, 0.0};
    empty.num_skipped = 4;
    const RecallResult m = MeanRecall({a, b, empty});
    EXPECT_DOUBLE_EQ(m.recall_at_n[0], 0.75);
    EXPECT_DOUBLE_EQ(m.recall_at_1pct, 0.75);
    EXPECT_EQ(m.num_queries, 12);
    EXPECT_EQ(m.num_skipped, 4);
    EXPECT_EQ(m.db_size, 200);
}

// Three runs along the same 10 places: A (sun, forward), B (night, forward), C (snow, reverse).
// The ranker is perfect except when C is the query run (it then returns the farthest place).
TEST(Protocol, CrossRunPairsConditionsAndDirections) {
    const std::vector<EvalRun> runs = {
        {"A", "sun", "forward"}, {"B", "night", "forward"}, {"C", "snow", "reverse"}};
    std::vector<EvalItem> items;
    for (int r = 0; r < 3; ++r)
        for (int i = 0; i < 10; ++i)
            items.push_back({r, i, {i * 100.0, 0}, i * 1.0, {r == 2 ? -1.0 : 1.0, 0}});
    int calls = 0;
    const RankFn rank = [&](const std::vector<int>& db, const std::vector<int>& queries, int k) {
        ++calls;
        EXPECT_EQ(k, 10);  // min(|db|, max(25, 1%))
        std::vector<std::vector<Match>> out;
        for (int q : queries) {
            std::vector<Match> m;
            for (size_t i = 0; i < db.size(); ++i)
                m.push_back({static_cast<int>(i),
                             static_cast<float>((items[db[i]].xy - items[q].xy).norm())});
            std::sort(m.begin(), m.end(),
                      [](const Match& a, const Match& b) { return a.distance < b.distance; });
            if (items[q].run == 2) std::reverse(m.begin(), m.end());
            out.push_back({m.front()});
        }
        return out;
    };
    const ProtocolResult r = EvaluateCrossRun(runs, items, rank, ProtocolConfig{});
    EXPECT_EQ(calls, 12);  // each pair once, and once more for its one revisit direction
    ASSERT_EQ(r.pairs.size(), 6u);
    EXPECT_DOUBLE_EQ(r.overall.recall_at_1(), 4.0 / 6);
    EXPECT_EQ(r.overall.num_queries, 60);
    EXPECT_DOUBLE_EQ(r.per_condition.at("sun").recall_at_1(), 1.0);
    EXPECT_DOUBLE_EQ(r.per_condition.at("night").recall_at_1(), 1.0);
    EXPECT_DOUBLE_EQ(r.per_condition.at("snow").recall_at_1(), 0.0);
    EXPECT_DOUBLE_EQ(r.per_direction.at("same").recall_at_1(), 1.0);
    EXPECT_DOUBLE_EQ(r.per_direction.at("reverse").recall_at_1(), 0.5);
    // Here every revisit's heading agrees with its runs' directions.
    EXPECT_DOUBLE_EQ(r.per_revisit_direction.at("same").recall_at_1(), 1.0);
    EXPECT_DOUBLE_EQ(r.per_revisit_direction.at("reverse").recall_at_1(), 0.5);
    EXPECT_EQ(r.open_set.size(), 60u);
}

TEST(Protocol, KittiSplitsEachRunAt170Seconds) {
    const std::vector<EvalRun> runs = {{"00", "unknown", "forward"}};
    std::vector<EvalItem> items;
    for (int i = 0; i < 30; ++i)
        items.push_back({0, i, {(i % 20) * 100.0, 0}, i * 10.0});  // 0..290 s
    size_t db_size = 0, query_count = 0;
    const RankFn rank = [&](const std::vector<int>& db, const std::vector<int>& queries, int) {
        db_size = db.size();
        query_count = std::max(query_count, queries.size());  // later calls: direction subsets
        for (int i : db) EXPECT_LT(items[i].time_s, 170.0);
        std::vector<std::vector<Match>> out;
        for (int q : queries) out.push_back({{items[q].frame % 20, 0.1f}});  // the same place
        return out;
    };
    const ProtocolResult r = EvaluateKitti(runs, items, rank, ProtocolConfig{});
    EXPECT_EQ(db_size, 17u);      // 0, 10, .., 160 s
    EXPECT_EQ(query_count, 13u);  // 170 .. 290 s
    // Queries at x = 1700 .. 1900 m have no database place within 25 m: skipped.
    EXPECT_EQ(r.overall.num_queries, 10);
    EXPECT_EQ(r.overall.num_skipped, 3);
    EXPECT_DOUBLE_EQ(r.overall.recall_at_1(), 1.0);
    EXPECT_EQ(r.per_direction.count("same"), 1u);
    EXPECT_EQ(r.per_revisit_direction.count("same"), 1u);
    EXPECT_EQ(r.per_revisit_direction.count("reverse"), 0u);  // no query drives the other way
}

// Long self-revisiting runs (coral sim --route tour): the kitti protocol reports revisits the
// same way and the other way separately, and each direction's open-set samples include the
// queries with no true place (its negatives).
TEST(Protocol, KittiSplitsRevisitsByDirection) {
    const std::vector<EvalRun> runs = {{"00", "unknown", "forward"}};
    std::vector<EvalItem> items;
    for (int i = 0; i < 10; ++i) items.push_back({0, i, {i * 100.0, 0}, i * 10.0, {1, 0}});
    for (int i = 0; i < 10; ++i)  // later: x = 0..900 again, even ones heading back (-x)
        items.push_back({0, 10 + i, {i * 100.0, 0}, 200.0 + i, {i % 2 ? 1.0 : -1.0, 0}});
    items.push_back({0, 20, {5000.0, 0}, 300.0, {1, 0}});  // no true place
    const RankFn rank = [&](const std::vector<int>&, const std::vector<int>& queries, int) {
        std::vector<std::vector<Match>> out;
        for (int q : queries) {
            // Same-direction queries find their place; reversed ones a wrong one.
            const bool same = items[q].heading.x() > 0;
            const int place = items[q].frame >= 20 ? 0 : (same ? items[q].frame - 10 : 9);
            out.push_back({{place, same ? 0.1f : 0.5f}});
        }
        return out;
    };
    ProtocolConfig config;
    config.kitti_database_s = 150.0;
    const ProtocolResult r = EvaluateKitti(runs, items, rank, config);
    EXPECT_EQ(r.overall.num_queries, 10);
    EXPECT_DOUBLE_EQ(r.overall.recall_at_1(), 0.5);
    ASSERT_EQ(r.per_revisit_direction.count("same"), 1u);
    ASSERT_EQ(r.per_revisit_direction.count("reverse"), 1u);
    EXPECT_EQ(r.per_revisit_direction.at("same").num_queries, 5);
    EXPECT_DOUBLE_EQ(r.per_revisit_direction.at("same").recall_at_1(), 1.0);
    EXPECT_DOUBLE_EQ(r.per_revisit_direction.at("reverse").recall_at_1(), 0.0);
    ASSERT_EQ(r.open_set_per_direction.at("same").size(), 6u);  // 5 revisits + 1 negative
    EXPECT_EQ(r.open_set_per_direction.at("reverse").size(), 6u);
    EXPECT_EQ(r.open_set.size(), 11u);
}

}  // namespace
