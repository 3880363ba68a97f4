// Read-your-writes parking (server/Recognizer.hpp): a request waiting for its robot's scan is
// served as soon as the scan lands, even when the scan and its wake-up arrive while the park loop
// is busy looking at the parked requests. It holds them outside its lock then, and such a
// wake-up used to be dropped: the request waited for the loop's next nap to end (at most 1 s,
// or its sync_wait_ms when shorter: 500 ms in the shipped config), which was the 8-robot
// bench's queue p99 of 400 - 490 ms. Fixed, it is served once the loop is through (here
// within about 100 ms of the scan: the slow integration the loop waits on).
#include <gtest/gtest.h>

#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "server/Recognizer.hpp"
#include "tests/integration/InProcessDoubles.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral::server {
namespace {

using namespace std::chrono_literals;

// Scans whose first point has intensity kGated block in AddScan (holding their session's lock,
// as a slow integration does) until the gate opens.
constexpr float kGated = 7.f;

struct Gate {
    std::mutex mutex;
    std::condition_variable cv;
    bool entered = false;
    bool open = false;
};

class GatedSource : public testing::PoseOnlySource {
  public:
    explicit GatedSource(Gate& gate) : gate_(gate) {}
    Status AddScan(PointView cloud, const Eigen::Isometry3d& T, TimestampNs stamp,
                   const PoseCovariance* covariance) override {
        if (!cloud.empty() && cloud.front().intensity == kGated) {
            std::unique_lock<std::mutex> lock(gate_.mutex);
            gate_.entered = true;
            gate_.cv.notify_all();
            gate_.cv.wait(lock, [&] { return gate_.open; });
        }
        return PoseOnlySource::AddScan(cloud, T, stamp, covariance);
    }

  private:
    Gate& gate_;
};

IndexConfig Linear() {
    IndexConfig c;
    c.kind = "linear";
    return c;
}

LidarCloud Cloud(float intensity) { return {LidarPoint{1.f, 2.f, 3.f, intensity}}; }

// Sessions whose gated scans hold their integration, and a map of one place.
struct GatedService {
    GatedService() {
        Place place;
        place.descriptor = {1.f, 0.f, 0.f, 0.f};
        EXPECT_TRUE(maps.AddPlace(place).ok());
    }
    Gate gate;
    SessionTable sessions{{}, [this] { return std::make_unique<GatedSource>(gate); }};
    MapManager maps{Linear(), "", 4};
};

RecognizerConfig OneWorker() {
    RecognizerConfig config;
    config.worker_threads = 1;
    config.sync_wait_ms = 20000;  // longer than the park loop's nap (1 s)
    config.verify.verify_k = 0;
    return config;
}

TEST(RecognizerPark, AScanLandingWhileTheParkLoopChecksWakesItsRequestAtOnce) {
    GatedService service;
    Gate& gate = service.gate;
    std::shared_ptr<Session> a = *service.sessions.Admit("a", "p");
    std::shared_ptr<Session> b = *service.sessions.Admit("b", "p");
    ASSERT_TRUE(a->AddScan(Cloud(0.f), Eigen::Isometry3d::Identity(), 100, nullptr).ok());
    ASSERT_TRUE(b->AddScan(Cloud(0.f), Eigen::Isometry3d::Identity(), 100, nullptr).ok());

    std::mutex mutex;
    std::condition_variable replied;
    std::map<uint64_t, SteadyClock::time_point> replies;
    Recognizer recognizer(OneWorker(), std::make_shared<testing::FakeModel>(0ms), service.sessions,
                          service.maps,
                          [&](const RecognizeJob& job, const RecognizeOutcome& outcome) {
                              EXPECT_TRUE(outcome.status.ok()) << outcome.status.ToString();
                              std::lock_guard<std::mutex> lock(mutex);
                              replies[job.request_id] = SteadyClock::now();
                              replied.notify_all();
                          });
    // Requests for scans at 200 ns of robots a and b: both parked, a first.
    for (auto [id, robot] : {std::pair{1, "a"}, std::pair{2, "b"}}) {
        RecognizeJob job;
        job.client_id = "c";
        job.request_id = id;
        job.robot_id = robot;
        job.k = 1;
        job.min_scan_stamp = 200;
        job.received = SteadyClock::now();
        job.deadline = job.received + 60s;
        recognizer.Submit(std::move(job));
        const auto until = SteadyClock::now() + 10s;
        while (recognizer.parked() < static_cast<size_t>(id) && SteadyClock::now() < until)
            std::this_thread::sleep_for(1ms);
        ASSERT_EQ(recognizer.parked(), static_cast<size_t>(id));
    }
    // b's scan holds b's session in a slow integration; the wake-up sends the park loop through
    // its jobs: a (still pending) and then b, where it waits for b's session.
    std::thread slow([&] {
        EXPECT_TRUE(b->AddScan(Cloud(kGated), Eigen::Isometry3d::Identity(), 200, nullptr).ok());
        recognizer.Wake();
    });
    {
        std::unique_lock<std::mutex> lock(gate.mutex);
        ASSERT_TRUE(gate.cv.wait_for(lock, 10s, [&] { return gate.entered; }));
    }
    recognizer.Wake();
    std::this_thread::sleep_for(200ms);  // the park loop reaches b (if not: a passes anyway)
    // a's scan lands meanwhile, and its wake-up comes while the loop holds the jobs.
    ASSERT_TRUE(a->AddScan(Cloud(0.f), Eigen::Isometry3d::Identity(), 200, nullptr).ok());
    const auto landed = SteadyClock::now();
    recognizer.Wake();
    std::this_thread::sleep_for(100ms);
    {
        std::lock_guard<std::mutex> lock(gate.mutex);
        gate.open = true;
    }
    gate.cv.notify_all();
    slow.join();

    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(replied.wait_for(lock, 15s, [&] { return replies.size() == 2; }));
    EXPECT_LT(replies[1] - landed, 700ms)
        << "request a waited for the park loop's nap although its scan had landed";
    lock.unlock();
    recognizer.Stop();
}

// Wake looks at the parked requests on the calling thread (the ingest thread whose scan just
// landed) and queues the ready ones itself: none is left parked when it returns.
TEST(RecognizerPark, WakeQueuesTheReadyRequestsOnItsOwnThread) {
    GatedService service;
    std::shared_ptr<Session> a = *service.sessions.Admit("a", "p");
    ASSERT_TRUE(a->AddScan(Cloud(0.f), Eigen::Isometry3d::Identity(), 100, nullptr).ok());
    std::mutex mutex;
    std::condition_variable replied;
    int replies = 0;
    Recognizer recognizer(OneWorker(), std::make_shared<testing::FakeModel>(0ms), service.sessions,
                          service.maps, [&](const RecognizeJob&, const RecognizeOutcome& outcome) {
                              EXPECT_TRUE(outcome.status.ok()) << outcome.status.ToString();
                              std::lock_guard<std::mutex> lock(mutex);
                              ++replies;
                              replied.notify_all();
                          });
    for (int round = 0; round < 20; ++round) {
        const TimestampNs stamp = 200 + 100 * round;
        RecognizeJob job;
        job.client_id = "c";
        job.request_id = static_cast<uint64_t>(round);
        job.robot_id = "a";
        job.min_scan_stamp = stamp;
        job.received = SteadyClock::now();
        job.deadline = job.received + 60s;
        recognizer.Submit(std::move(job));
        const auto until = SteadyClock::now() + 10s;
        while (recognizer.parked() == 0 && SteadyClock::now() < until)
            std::this_thread::sleep_for(1ms);
        ASSERT_EQ(recognizer.parked(), 1u);
        ASSERT_TRUE(a->AddScan(Cloud(0.f), Eigen::Isometry3d::Identity(), stamp, nullptr).ok());
        recognizer.Wake();
        EXPECT_EQ(recognizer.parked(), 0u) << "round " << round;
        std::unique_lock<std::mutex> lock(mutex);
        ASSERT_TRUE(replied.wait_for(lock, 10s, [&] { return replies == round + 1; }));
    }
    recognizer.Stop();
}

}  // namespace
}  // namespace coral::server
