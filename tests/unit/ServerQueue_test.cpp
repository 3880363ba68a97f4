// BoundedQueue (OVERLOADED instead of silent drops, batches) and IngestPool (per-robot order,
// dropped items reported).
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "server/BoundedQueue.hpp"
#include "server/IngestPool.hpp"

namespace coral::server {
namespace {

TEST(BoundedQueue, RefusesWhenFullAndKeepsTheItem) {
    BoundedQueue<std::string> q(2);
    std::string a = "a", b = "b", c = "c";
    EXPECT_TRUE(q.TryPush(a));
    EXPECT_TRUE(q.TryPush(b));
    EXPECT_FALSE(q.TryPush(c));
    EXPECT_EQ(c, "c");  // untouched, so the caller can still answer it
    EXPECT_EQ(q.size(), 2u);
}

TEST(BoundedQueue, PopBatchTakesUpToNInOrder) {
    BoundedQueue<int> q(10);
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(q.TryPush(i));
    auto first = q.PopBatch(3);
    ASSERT_EQ(first.size(), 3u);
    EXPECT_EQ(first[0], 0);
    EXPECT_EQ(first[2], 2);
    auto second = q.PopBatch(3);
    ASSERT_EQ(second.size(), 2u);
    EXPECT_EQ(second[1], 4);
}

TEST(BoundedQueue, CloseReturnsQueuedItemsAndWakesConsumers) {
    BoundedQueue<int> q(4);
    int one = 1;
    ASSERT_TRUE(q.TryPush(one));
    std::vector<int> rest = q.Close();
    ASSERT_EQ(rest.size(), 1u);
    std::thread consumer([&] { EXPECT_TRUE(q.PopBatch(4).empty()); });
    consumer.join();
    int two = 2;
    EXPECT_FALSE(q.TryPush(two));
}

TEST(IngestPool, KeepsOrderPerRobot) {
    std::mutex m;
    std::map<std::string, std::vector<int>> seen;
    {
        IngestPool pool(2, 1000);
        for (int i = 0; i < 200; ++i) {
            for (const char* robot : {"r1", "r2", "r3"}) {
                pool.Post(
                    robot,
                    [&, i, robot] {
                        std::lock_guard<std::mutex> lock(m);
                        seen[robot].push_back(i);
                    },
                    [] {});
            }
        }
        pool.Stop();
    }
    for (const auto& [robot, values] : seen) {
        ASSERT_EQ(values.size(), 200u) << robot;
        for (int i = 0; i < 200; ++i) EXPECT_EQ(values[i], i) << robot;
    }
}

TEST(IngestPool, DropsTheOldestAndRunsItsDropHandler) {
    IngestPool pool(1, 2);
    std::mutex m;
    std::condition_variable cv;
    bool release = false;
    std::atomic<int> ran{0}, dropped{0};
    // Block the lane so that later posts pile up.
    pool.Post(
        "r",
        [&] {
            std::unique_lock<std::mutex> lock(m);
            cv.wait(lock, [&] { return release; });
        },
        [&] { ++dropped; });
    // Wait until the blocker runs (the lane is empty again).
    while (pool.pending() != 0) std::this_thread::yield();
    int kept = 0;
    for (int i = 0; i < 5; ++i)
        kept += pool.Post(
                    "r", [&] { ++ran; }, [&] { ++dropped; })
                    ? 1
                    : 0;
    EXPECT_EQ(kept, 2);
    EXPECT_EQ(dropped.load(), 3);
    EXPECT_EQ(pool.dropped(), 3);
    {
        std::lock_guard<std::mutex> lock(m);
        release = true;
    }
    cv.notify_all();
    pool.Stop();
    EXPECT_EQ(ran.load(), 2);
}

}  // namespace
}  // namespace coral::server
