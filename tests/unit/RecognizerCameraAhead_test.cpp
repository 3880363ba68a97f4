// The camera's share made ahead (RecognizerConfig::camera_ahead, issue 15): a request that waits
// for its robot's scan gets its frame's visual stream made by the worker meanwhile, whether the
// frame was there when it was parked or landed after; the network then takes it for that frame.
#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "common/net/CameraFeatures.hpp"
#include "server/Recognizer.hpp"
#include "tests/integration/InProcessDoubles.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral::server {
namespace {

using namespace std::chrono_literals;

// Keeps the robot's frame and hands it to the observation, as the production source does.
class FrameSource : public testing::PoseOnlySource {
  public:
    Status SetCamera(const cv::Mat& image, const CameraIntrinsics&, const Eigen::Isometry3d&,
                     TimestampNs) override {
        frame_ = image;
        return Status::Ok();
    }
    cv::Mat Camera() const override { return frame_; }
    Result<PlaceObservation> Build() const override {
        Result<PlaceObservation> obs = PoseOnlySource::Build();
        if (obs.ok()) obs->image = frame_;
        return obs;
    }

  private:
    cv::Mat frame_;
};

// Counts the shares it makes and which observations came with their own frame's share.
class AheadModel : public testing::FakeModel {
  public:
    AheadModel() : FakeModel(0ms) {}
    using FakeModel::Embed;
    Result<std::shared_ptr<const CameraFeatures>> EncodeCamera(
        const cv::Mat& frame) const override {
        std::lock_guard<std::mutex> lock(mutex);
        ++encoded;
        auto f = std::make_shared<CameraFeatures>();
        f->model = this;
        f->frame = frame;
        return std::shared_ptr<const CameraFeatures>(std::move(f));
    }
    Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch,
        const std::vector<std::shared_ptr<const CameraFeatures>>& cameras) const override {
        {
            std::lock_guard<std::mutex> lock(mutex);
            for (size_t i = 0; i < batch.size(); ++i) {
                const bool fits = i < cameras.size() && cameras[i] &&
                                  cameras[i]->frame.data == batch[i]->image.data;
                (fits ? with_share : without_share)++;
            }
        }
        return FakeModel::Embed(batch);
    }
    mutable std::mutex mutex;
    mutable int encoded = 0, with_share = 0, without_share = 0;
};

cv::Mat Frame() { return cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30)); }
LidarCloud Cloud() { return {LidarPoint{1.f, 2.f, 3.f, 0.f}}; }

struct Service {
    Service() {
        Place place;
        place.descriptor = {1.f, 0.f, 0.f, 0.f};
        EXPECT_TRUE(maps.AddPlace(place).ok());
    }
    SessionTable sessions{{}, [] { return std::make_unique<FrameSource>(); }};
    MapManager maps{[] {
                        IndexConfig c;
                        c.kind = "linear";
                        return c;
                    }(),
                    "", 4};
};

struct Replies {
    std::mutex mutex;
    std::condition_variable cv;
    int ok = 0;
    Recognizer::ReplyFn Fn() {
        return [this](const RecognizeJob&, const RecognizeOutcome& outcome) {
            EXPECT_TRUE(outcome.status.ok()) << outcome.status.ToString();
            std::lock_guard<std::mutex> lock(mutex);
            ++ok;
            cv.notify_all();
        };
    }
    bool WaitFor(int n) {
        std::unique_lock<std::mutex> lock(mutex);
        return cv.wait_for(lock, 10s, [&] { return ok >= n; });
    }
};

RecognizerConfig Config(bool camera_ahead) {
    RecognizerConfig config;
    config.worker_threads = 1;
    config.sync_wait_ms = 20000;
    config.verify.verify_k = 0;
    config.camera_ahead = camera_ahead;
    return config;
}

RecognizeJob Request(uint64_t id, TimestampNs scan, TimestampNs camera) {
    RecognizeJob job;
    job.client_id = "c";
    job.request_id = id;
    job.robot_id = "a";
    job.min_scan_stamp = scan;
    job.min_camera_stamp = camera;
    job.received = SteadyClock::now();
    job.deadline = job.received + 60s;
    return job;
}

// Waits until `done` holds (the worker runs on its own thread).
template <typename F>
bool Eventually(F done) {
    const auto until = SteadyClock::now() + 10s;
    while (!done() && SteadyClock::now() < until) std::this_thread::sleep_for(1ms);
    return done();
}

void Scan(Session& robot, TimestampNs stamp) {
    ASSERT_TRUE(robot.AddScan(Cloud(), Eigen::Isometry3d::Identity(), stamp, nullptr).ok());
}
void Camera(Session& robot, TimestampNs stamp) {
    ASSERT_TRUE(robot.SetCamera(Frame(), {}, Eigen::Isometry3d::Identity(), stamp).ok());
}

// Submits a request for scan 200 and frame 150 and waits until it is parked.
void SubmitAndPark(Recognizer& recognizer, uint64_t id) {
    recognizer.Submit(Request(id, 200, 150));
    ASSERT_TRUE(Eventually([&] { return recognizer.parked() == 1; }));
}

// Lands scan 200, waits for the reply and stops the recognizer.
void LandScanAndStop(Recognizer& recognizer, Session& robot, Replies& replies, int replied) {
    Scan(robot, 200);
    recognizer.Wake();
    ASSERT_TRUE(replies.WaitFor(replied));
    recognizer.Stop();
}

// One robot "a" with a service, a counting model and the replies.
class RecognizerCameraAhead : public ::testing::Test {
  protected:
    Service service;
    std::shared_ptr<AheadModel> model = std::make_shared<AheadModel>();
    Replies replies;
    std::shared_ptr<Session> a = *service.sessions.Admit("a", "p");
};

TEST_F(RecognizerCameraAhead, FrameThereBeforeTheScan) {
    Recognizer recognizer(Config(true), model, service.sessions, service.maps, replies.Fn());
    Scan(*a, 100);
    Camera(*a, 150);
    SubmitAndPark(recognizer, 1);  // the frame is there, the scan not yet
    EXPECT_EQ(model->encoded, 1);
    LandScanAndStop(recognizer, *a, replies, 1);
    EXPECT_EQ(model->with_share, 1);
    EXPECT_EQ(model->without_share, 0);
}

TEST_F(RecognizerCameraAhead, FrameLandingWhileTheRequestWaitsForItsScan) {
    Recognizer recognizer(Config(true), model, service.sessions, service.maps, replies.Fn());
    Scan(*a, 100);
    SubmitAndPark(recognizer, 1);  // neither its scan nor its frame yet
    EXPECT_EQ(model->encoded, 0);
    Camera(*a, 150);
    recognizer.Wake();  // to the worker, which makes the share and parks it again
    ASSERT_TRUE(Eventually([&] {
        std::lock_guard<std::mutex> lock(model->mutex);
        return model->encoded == 1 && recognizer.parked() == 1;
    }));
    // Another robot's data landing wakes the parked requests again: the share is not made twice.
    recognizer.Wake();
    std::this_thread::sleep_for(50ms);
    EXPECT_EQ(recognizer.parked(), 1u);
    LandScanAndStop(recognizer, *a, replies, 1);
    EXPECT_EQ(model->encoded, 1);
    EXPECT_EQ(model->with_share, 1);
    EXPECT_EQ(model->without_share, 0);
}

TEST_F(RecognizerCameraAhead, OffOrNothingToWaitFor) {
    {
        Recognizer off(Config(false), model, service.sessions, service.maps, replies.Fn());
        Scan(*a, 100);
        Camera(*a, 150);
        SubmitAndPark(off, 1);
        LandScanAndStop(off, *a, replies, 1);
    }
    EXPECT_EQ(model->encoded, 0);
    EXPECT_EQ(model->without_share, 1);
    // On, but the scan is already there: served at once, nothing made ahead.
    Recognizer on(Config(true), model, service.sessions, service.maps, replies.Fn());
    on.Submit(Request(2, 200, 150));
    ASSERT_TRUE(replies.WaitFor(2));
    on.Stop();
    EXPECT_EQ(model->encoded, 0);
    EXPECT_EQ(model->without_share, 2);
}

}  // namespace
}  // namespace coral::server
