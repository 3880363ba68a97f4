// The server threads' warm-up (server/ThreadWarmUp.hpp): the synthetic robot is a full scan
// of a walled yard and a camera frame looking ahead; a recognition worker's warm-up embeds the
// robot alone and at the largest batch and registers it against itself, through the production
// observation source and a real (untrained lite) network; failures are errors naming the
// thread; and the ingest pool and the recognizer run the hook once on each of their threads
// before its first task.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "server/ElevationSource.hpp"
#include "server/IngestPool.hpp"
#include "server/Recognizer.hpp"
#include "server/ThreadWarmUp.hpp"
#include "tests/integration/InProcessDoubles.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral::server {
namespace {

using namespace std::chrono_literals;

std::shared_ptr<DescriptorModel> LiteModel() {
    static std::shared_ptr<DescriptorModel> model = [] {
        auto m = DescriptorModel::CreateUntrained("lite", 3);
        EXPECT_TRUE(m.ok()) << m.status().ToString();
        return m.ok() ? *m : nullptr;
    }();
    return model;
}

ObservationSourceFactory Sources(const ModelInfo& model) {
    auto factory = MakeElevationSourceFactory(ServerConfig{}, model);
    EXPECT_TRUE(factory.ok()) << factory.status().ToString();
    return *factory;
}

TEST(ThreadWarmUp, TheRobotIsAFullScanOfAWalledYardAndAFrameOfACameraLookingAhead) {
    const WarmUpRobot robot = MakeWarmUpRobot();
    EXPECT_EQ(robot.cloud.size(), 64u * 1875u);  // every ray meets the ground, a wall or the box
    for (const LidarPoint& p : robot.cloud) {
        const double range = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
        ASSERT_TRUE(std::isfinite(range));
        ASSERT_GT(range, 1.7);   // the nearest: the ground below the sensor
        ASSERT_LT(range, 18.0);  // the farthest: a corner of the yard
    }
    EXPECT_EQ(robot.image.cols, 640);
    EXPECT_EQ(robot.image.rows, 480);
    EXPECT_EQ(robot.image.type(), CV_8UC3);

    // Through the production source, as the threads do: walls in the elevation image and
    // cells that the camera sees.
    std::shared_ptr<DescriptorModel> model = LiteModel();
    ASSERT_TRUE(model);
    auto source = Sources(model->info())();
    ASSERT_TRUE(source->AddScan(robot.cloud, robot.T_world_lidar[0], 1, nullptr).ok());
    ASSERT_TRUE(source->AddScan(robot.cloud, robot.T_world_lidar[1], 2, nullptr).ok());
    ASSERT_TRUE(source->SetCamera(robot.image, robot.intrinsics, robot.T_lidar_camera, 2).ok());
    Result<PlaceObservation> obs = source->Build();
    ASSERT_TRUE(obs.ok()) << obs.status().ToString();
    const cv::Mat& height = obs->elevation.height_m;
    int walls = 0, ground = 0;
    for (int r = 0; r < height.rows; ++r)
        for (int c = 0; c < height.cols; ++c) {
            const float h = height.at<float>(r, c);  // relative to the LiDAR, 1.73 m up
            walls += h > 0.5f;
            ground += std::abs(h + 1.73f) < 0.2f;
        }
    EXPECT_GT(walls, 20);
    EXPECT_GT(ground, 100);
    int seen = 0;
    for (uint8_t m : obs->projection.mask) seen += m != 0;
    EXPECT_GT(seen, 100);
}

TEST(ThreadWarmUp, ARecognitionThreadEmbedsAloneAndAtTheLargestBatchAndVerifiesTheRobot) {
    std::shared_ptr<DescriptorModel> model = LiteModel();
    ASSERT_TRUE(model);
    const WarmUpRobot robot = MakeWarmUpRobot();
    VerifyConfig verify;
    Result<WarmUpReport> r =
        WarmRecognitionThread(Sources(model->info()), *model, verify, 4, robot);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->descriptors, 1 + 4);
    EXPECT_TRUE(r->verified);
    EXPECT_GT(r->ms, 0.f);

    verify.verify_k = 0;  // verification off: nothing to register
    r = WarmRecognitionThread(Sources(model->info()), *model, verify, 1, robot);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->descriptors, 1);
    EXPECT_FALSE(r->verified);

    Result<WarmUpReport> ingest = WarmIngestThread(Sources(model->info()), robot);
    ASSERT_TRUE(ingest.ok()) << ingest.status().ToString();
    EXPECT_EQ(ingest->descriptors, 0);
}

class RefusingSource : public testing::PoseOnlySource {
  public:
    explicit RefusingSource(bool throws) : throws_(throws) {}
    Status AddScan(PointView, const Eigen::Isometry3d&, TimestampNs,
                   const PoseCovariance*) override {
        if (throws_) throw std::runtime_error("out of cells");
        return Status::BadInput("no scans today");
    }

  private:
    bool throws_;
};

TEST(ThreadWarmUp, ASourceThatRefusesOrThrowsIsAnErrorNamingTheThread) {
    const WarmUpRobot robot = MakeWarmUpRobot();
    for (bool throws : {false, true}) {
        ObservationSourceFactory sources = [throws] {
            return std::make_unique<RefusingSource>(throws);
        };
        Result<WarmUpReport> ingest = WarmIngestThread(sources, robot);
        ASSERT_FALSE(ingest.ok());
        EXPECT_EQ(ingest.status().code(), throws ? StatusCode::kInternal : StatusCode::kBadInput);
        EXPECT_NE(ingest.status().message().find("warming an ingest thread"), std::string::npos);
        EXPECT_NE(ingest.status().message().find(throws ? "out of cells" : "no scans today"),
                  std::string::npos);
        Result<WarmUpReport> worker =
            WarmRecognitionThread(sources, testing::FakeModel(0ms), VerifyConfig{}, 4, robot);
        ASSERT_FALSE(worker.ok());
        EXPECT_NE(worker.status().message().find("warming a recognition thread"),
                  std::string::npos);
    }
}

thread_local bool warmed = false;

// Counts the threads the hook ran on and marks each one.
struct WarmCount {
    std::mutex mutex;
    std::set<std::thread::id> threads;
    std::function<void()> Hook() {
        return [this] {
            std::this_thread::sleep_for(50ms);  // a task posted meanwhile must wait for it
            std::lock_guard<std::mutex> lock(mutex);
            threads.insert(std::this_thread::get_id());
            warmed = true;
        };
    }
};

TEST(ThreadWarmUp, EachIngestThreadRunsTheHookOnceBeforeItsFirstTask) {
    WarmCount count;
    std::atomic<int> ran{0}, cold{0};
    {
        IngestPool pool(2, 8, 64, count.Hook());
        for (int i = 0; i < 8; ++i)
            for (int stream : {0, 1})
                pool.Post(
                    "robot" + std::to_string(i),
                    [&] {
                        cold += !warmed;
                        ++ran;
                    },
                    [] {}, stream);
        pool.Stop();
    }
    EXPECT_EQ(ran.load(), 16);
    EXPECT_EQ(cold.load(), 0);
    EXPECT_EQ(count.threads.size(), 2u);
}

TEST(ThreadWarmUp, EachRecognitionWorkerRunsTheHookOnceBeforeItServes) {
    WarmCount count;
    SessionTable sessions{{}, [] { return std::make_unique<testing::PoseOnlySource>(); }};
    IndexConfig index;
    index.kind = "linear";
    MapManager maps{index, "", 4};
    RecognizerConfig config;
    config.worker_threads = 2;
    config.admission = false;
    config.warm_up = count.Hook();
    std::mutex mutex;
    std::condition_variable replied;
    int replies = 0, cold = 0;
    {
        Recognizer recognizer(config, std::make_shared<testing::FakeModel>(0ms), sessions, maps,
                              [&](const RecognizeJob&, const RecognizeOutcome& outcome) {
                                  EXPECT_EQ(outcome.status.code(), StatusCode::kNotReady);
                                  std::lock_guard<std::mutex> lock(mutex);
                                  cold += !warmed;
                                  ++replies;
                                  replied.notify_all();
                              });
        for (uint64_t id = 1; id <= 6; ++id) {
            RecognizeJob job;
            job.request_id = id;
            job.robot_id = "nobody";  // no scans yet: answered NOT_READY by a worker
            job.k = 1;
            job.received = SteadyClock::now();
            job.deadline = job.received + 60s;
            recognizer.Submit(std::move(job));
        }
        std::unique_lock<std::mutex> lock(mutex);
        ASSERT_TRUE(replied.wait_for(lock, 10s, [&] { return replies == 6; }));
    }
    EXPECT_EQ(cold, 0);
    EXPECT_EQ(count.threads.size(), 2u);
}

}  // namespace
}  // namespace coral::server
