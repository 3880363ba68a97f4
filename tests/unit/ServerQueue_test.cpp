// BoundedQueue (OVERLOADED instead of silent drops, batches) and IngestPool (per-robot order,
// per-robot bounds so a flood drops only its own items, dropped items reported, throwing tasks
// survived).
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <future>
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

// An item wakes the consumer that began waiting last, so that under light load one worker (and
// its core's caches) serves every request.
TEST(BoundedQueue, AnItemWakesTheConsumerThatWaitedLast) {
    BoundedQueue<int> q(8);
    auto wait_for_waiting = [&](size_t n) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (q.waiting() != n && std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        return q.waiting() == n;
    };
    std::mutex mutex;
    std::vector<std::pair<char, int>> got;  // (consumer, item)
    auto consume = [&](char name) {
        for (;;) {
            std::vector<int> batch = q.PopBatch(1);
            if (batch.empty()) return;
            std::lock_guard<std::mutex> lock(mutex);
            got.push_back({name, batch[0]});
        }
    };
    std::thread a(consume, 'a');
    ASSERT_TRUE(wait_for_waiting(1));
    std::thread b(consume, 'b');
    ASSERT_TRUE(wait_for_waiting(2));
    for (int item = 1; item <= 3; ++item) {  // b waited last, and after each item again
        ASSERT_TRUE(q.TryPush(item));
        ASSERT_TRUE(wait_for_waiting(2));
    }
    int again = 4;
    ASSERT_TRUE(q.PushAgain(again));
    ASSERT_TRUE(wait_for_waiting(2));
    q.Close();
    a.join();
    b.join();
    const std::vector<std::pair<char, int>> want = {{'b', 1}, {'b', 2}, {'b', 3}, {'b', 4}};
    EXPECT_EQ(got, want);
    EXPECT_EQ(q.waiting(), 0u);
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

// A robot's camera frames (stream 1) run on another lane than its scans (stream 0), so a frame
// is made ready while the scan beside it is integrated; each stream keeps its own order and its
// own queue bound. The camera task must run while the robot's scan task is blocked: a pool that
// put both on one lane never runs it (the wait below is a hang guard, not a timing).
TEST(IngestPool, ARobotsCameraStreamRunsBesideItsScanStream) {
    IngestPool pool(2, 4, 64);
    auto gate = std::make_shared<std::promise<void>>();
    std::shared_future<void> open = gate->get_future().share();
    std::promise<void> camera_ran;
    ASSERT_TRUE(pool.Post(
        "r1", [open] { open.wait(); }, [] {}, 0));
    ASSERT_TRUE(pool.Post(
        "r1", [&] { camera_ran.set_value(); }, [] {}, 1));
    EXPECT_EQ(camera_ran.get_future().wait_for(std::chrono::seconds(30)),
              std::future_status::ready);
    // The scan stream's bound is its own: 4 more scans queue behind the blocked one without
    // dropping a camera frame, the 5th drops the oldest scan.
    int dropped_scans = 0, dropped_frames = 0;
    for (int i = 0; i < 5; ++i)
        pool.Post(
            "r1", [] {}, [&] { ++dropped_scans; }, 0);
    for (int i = 0; i < 2; ++i)
        pool.Post(
            "r1", [] {}, [&] { ++dropped_frames; }, 1);
    EXPECT_EQ(dropped_scans, 1);
    EXPECT_EQ(dropped_frames, 0);
    gate->set_value();
    pool.Stop();
}

TEST(IngestPool, StreamsKeepTheirOrderOnOneLaneToo) {
    std::mutex m;
    std::vector<std::string> seen;
    {
        IngestPool pool(1, 1000, 1000);
        for (int i = 0; i < 50; ++i) {
            for (int stream : {0, 1}) {
                pool.Post(
                    "r1",
                    [&, i, stream] {
                        std::lock_guard<std::mutex> lock(m);
                        seen.push_back(std::to_string(stream) + ":" + std::to_string(i));
                    },
                    [] {}, stream);
            }
        }
        pool.Stop();
    }
    ASSERT_EQ(seen.size(), 100u);
    int next[2] = {0, 0};
    for (const std::string& s : seen) {
        const int stream = s[0] - '0';
        EXPECT_EQ(s.substr(2), std::to_string(next[stream]++)) << s;
    }
}

}  // namespace
}  // namespace coral::server
