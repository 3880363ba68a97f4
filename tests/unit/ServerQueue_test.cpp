// BoundedQueue (OVERLOADED instead of silent drops, batches) and IngestPool (per-robot order,
// per-robot bounds so a flood drops only its own items, dropped items reported, throwing tasks
// survived).
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <memory>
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
        IngestPool pool(2, 1000, 1000);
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
    IngestPool pool(1, 2, 64);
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

// Blocks the pool's only lane until released, so that posts pile up behind it. The state lives
// in the task too: a blocker that goes out of scope while the lane thread is still waking from
// its wait (as RobotsTakeTurns' does) must not leave that thread reading a dead stack frame
// (AddressSanitizer: stack-use-after-scope, found by the sanitizer suite).
class LaneBlocker {
  public:
    explicit LaneBlocker(IngestPool& pool) : state_(std::make_shared<State>()) {
        pool.Post(
            "blocker",
            [state = state_] {
                std::unique_lock<std::mutex> lock(state->m);
                state->cv.wait(lock, [&] { return state->release; });
            },
            [] {});
        while (pool.pending() != 0) std::this_thread::yield();
    }
    void Release() {
        {
            std::lock_guard<std::mutex> lock(state_->m);
            state_->release = true;
        }
        state_->cv.notify_all();
    }
    ~LaneBlocker() { Release(); }

  private:
    struct State {
        std::mutex m;
        std::condition_variable cv;
        bool release = false;
    };
    std::shared_ptr<State> state_;
};

// Issue 12 item 4: a full lane used to drop the oldest task whoever it belonged to, so one
// robot's flood pushed out another robot's scan.
TEST(IngestPool, AFloodingRobotDropsOnlyItsOwnTasks) {
    IngestPool pool(1, 4, 64);
    LaneBlocker blocker(pool);
    std::atomic<int> real_ran{0}, real_dropped{0}, flood_dropped{0};
    ASSERT_TRUE(pool.Post(
        "real", [&] { ++real_ran; }, [&] { ++real_dropped; }));
    for (int i = 0; i < 500; ++i)
        pool.Post(
            "flood", [] {}, [&] { ++flood_dropped; });
    EXPECT_EQ(real_dropped.load(), 0);
    EXPECT_EQ(flood_dropped.load(), 496);  // the flood keeps its newest 4
    blocker.Release();
    pool.Stop();
    EXPECT_EQ(real_ran.load(), 1);
}

TEST(IngestPool, AFullLaneDropsFromTheLongestQueue) {
    IngestPool pool(1, 100, 10);
    LaneBlocker blocker(pool);
    std::atomic<int> a_dropped{0}, b_dropped{0};
    for (int i = 0; i < 8; ++i)
        pool.Post(
            "a", [] {}, [&] { ++a_dropped; });
    for (int i = 0; i < 2; ++i)
        pool.Post(
            "b", [] {}, [&] { ++b_dropped; });
    // The lane holds 10; one more from b drops a's oldest (a has the longest queue).
    EXPECT_FALSE(pool.Post(
        "b", [] {}, [&] { ++b_dropped; }));
    EXPECT_EQ(a_dropped.load(), 1);
    EXPECT_EQ(b_dropped.load(), 0);
    EXPECT_EQ(pool.pending(), 10u);
}

TEST(IngestPool, RobotsTakeTurns) {
    IngestPool pool(1, 100, 100);
    std::vector<std::string> order;
    std::mutex m;
    {
        LaneBlocker blocker(pool);
        for (int i = 0; i < 3; ++i) {
            for (const char* robot : {"a", "b"}) {
                pool.Post(
                    robot,
                    [&, robot] {
                        std::lock_guard<std::mutex> lock(m);
                        order.push_back(robot);
                    },
                    [] {});
            }
        }
        // a posted all three first in each round, but a's three never run back to back.
    }
    pool.Stop();
    ASSERT_EQ(order.size(), 6u);
    for (size_t i = 1; i < order.size(); ++i) EXPECT_NE(order[i], order[i - 1]) << i;
}

// Issue 12 item 1: an exception in an ingest task used to reach std::terminate.
TEST(IngestPool, ATaskThatThrowsIsCountedAndTheLaneGoesOn) {
    IngestPool pool(1, 8, 8);
    std::atomic<int> ran{0};
    pool.Post(
        "r", [] { throw std::runtime_error("bad scan"); }, [] {});
    pool.Post(
        "r", [] { throw 42; }, [] {});
    pool.Post(
        "r", [&] { ++ran; }, [] {});
    pool.Stop();
    EXPECT_EQ(ran.load(), 1);
    EXPECT_EQ(pool.failed(), 2);
}

TEST(BoundedQueue, PushAgainGoesPastTheCapacityButNotPastClose) {
    BoundedQueue<int> q(1);
    int a = 1, b = 2, c = 3;
    ASSERT_TRUE(q.TryPush(a));
    EXPECT_FALSE(q.TryPush(b));
    EXPECT_TRUE(q.PushAgain(b));
    EXPECT_EQ(q.size(), 2u);
    q.Close();
    EXPECT_FALSE(q.PushAgain(c));
}

}  // namespace
}  // namespace coral::server
