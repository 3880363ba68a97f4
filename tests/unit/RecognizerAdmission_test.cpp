// Admission control of the recognition queue (issue 16 item 4): a request whose deadline the
// queue cannot meet is answered OVERLOADED at submission with the reason, a worker refuses a
// request with less time left than a batch takes, requests that can be met are served, and the
// service-time estimate follows the measured batches. A manual clock and a model that waits for
// the test make every figure exact.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "server/Admission.hpp"
#include "server/Recognizer.hpp"
#include "tests/unit/ServerDoubles.hpp"

namespace coral::server {
namespace {

using std::chrono::milliseconds;

class ManualClock {
  public:
    SteadyClock::time_point Now() const { return base_ + milliseconds(ms_.load()); }
    void Advance(int ms) { ms_ += ms; }

  private:
    const SteadyClock::time_point base_ = SteadyClock::now();
    std::atomic<int64_t> ms_{0};
};

// Embeds once the test opens its gate (closed: a worker stays busy), then advances the manual
// clock by advance_ms, the batch's network time.
class GatedModel : public DescriptorModel {
  public:
    GatedModel(ManualClock& clock, bool open) : clock_(clock), open_(open) {
        info_.descriptor_dim = 4;
    }
    const ModelInfo& info() const override { return info_; }
    Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch) const override {
        std::unique_lock<std::mutex> lock(mutex_);
        ++entered_;
        cv_.notify_all();
        cv_.wait(lock, [&] { return open_; });
        clock_.Advance(advance_ms_);
        return std::vector<Descriptor>(batch.size(), Descriptor{1.f, 0.f, 0.f, 0.f});
    }
    Status Save(const std::string&) const override { return Status::Internal("a test double"); }

    void Open(int advance_ms) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            open_ = true;
            advance_ms_ = advance_ms;
        }
        cv_.notify_all();
    }
    void SetAdvance(int advance_ms) {
        std::lock_guard<std::mutex> lock(mutex_);
        advance_ms_ = advance_ms;
    }
    bool WaitEntered(int n) const {
        std::unique_lock<std::mutex> lock(mutex_);
        return cv_.wait_for(lock, std::chrono::seconds(10), [&] { return entered_ >= n; });
    }

  private:
    ManualClock& clock_;
    ModelInfo info_;
    mutable std::mutex mutex_;
    mutable std::condition_variable cv_;
    mutable int entered_ = 0;
    bool open_;
    int advance_ms_ = 0;
};

IndexConfig Linear() {
    IndexConfig c;
    c.kind = "linear";
    return c;
}

class RecognizerAdmission : public ::testing::Test {
  protected:
    RecognizerAdmission()
        : sessions_({}, [] { return std::make_unique<testing::PoseOnlySource>(); }),
          maps_(Linear(), "", 4) {
        Place place;
        place.descriptor = {1.f, 0.f, 0.f, 0.f};
        place.run = "line";
        EXPECT_TRUE(maps_.AddPlace(place).ok());
        auto session = sessions_.Admit("r1", "p1");
        EXPECT_TRUE(session.ok());
        EXPECT_TRUE((*session)
                        ->AddScan(LidarCloud{LidarPoint{1.f, 2.f, 3.f, 0.f}},
                                  Eigen::Isometry3d::Identity(), 100, nullptr)
                        .ok());
    }
    ~RecognizerAdmission() override {
        if (model_) model_->Open(0);
        if (recognizer_) recognizer_->Stop();
    }

    void Start(bool gate_open, bool admission = true) {
        model_ = std::make_shared<GatedModel>(clock_, gate_open);
        RecognizerConfig config;
        config.worker_threads = 1;
        config.max_batch = 1;
        config.admission = admission;
        config.verify.verify_k = 0;
        recognizer_ = std::make_unique<Recognizer>(
            config, model_, sessions_, maps_,
            [this](const RecognizeJob& job, const RecognizeOutcome& outcome) {
                {
                    std::lock_guard<std::mutex> lock(mutex_);
                    replies_[job.request_id] = outcome;
                }
                cv_.notify_all();
            },
            [this] { return clock_.Now(); });
    }

    void Submit(uint64_t id, int deadline_ms) {
        RecognizeJob job;
        job.client_id = "c";
        job.request_id = id;
        job.robot_id = "r1";
        job.received = clock_.Now();
        job.deadline = job.received + milliseconds(deadline_ms);
        recognizer_->Submit(std::move(job));
    }
    bool Answered(uint64_t id) {
        std::lock_guard<std::mutex> lock(mutex_);
        return replies_.count(id) > 0;
    }
    RecognizeOutcome WaitReply(uint64_t id) {
        std::unique_lock<std::mutex> lock(mutex_);
        EXPECT_TRUE(
            cv_.wait_for(lock, std::chrono::seconds(10), [&] { return replies_.count(id); }))
            << "no reply to request " << id;
        return replies_[id];
    }
    // The estimate is updated after the batch's replies went out: wait for it.
    void ExpectEstimate(double batch_ms) {
        const auto until = SteadyClock::now() + std::chrono::seconds(10);
        while (recognizer_->service_time().batch_ms() != batch_ms && SteadyClock::now() < until)
            std::this_thread::sleep_for(milliseconds(1));
        EXPECT_DOUBLE_EQ(recognizer_->service_time().batch_ms(), batch_ms);
    }
    // Until the worker has taken its batch (it waits in the model or is about to).
    void WaitWorkerBusy(int entered) {
        ASSERT_TRUE(model_->WaitEntered(entered));
        EXPECT_EQ(recognizer_->idle_workers(), 0);
    }

    ManualClock clock_;
    SessionTable sessions_;
    MapManager maps_;
    std::shared_ptr<GatedModel> model_;
    std::unique_ptr<Recognizer> recognizer_;
    std::mutex mutex_;
    std::condition_variable cv_;
    std::map<uint64_t, RecognizeOutcome> replies_;
};

TEST_F(RecognizerAdmission, ARequestWhoseDeadlineCannotBeMetIsRefusedAtOnce) {
    Start(/*gate_open=*/false);
    recognizer_->service_time().Record(400);  // 400 ms a batch
    Submit(1, 2000);                          // a worker is idle: taken at once
    WaitWorkerBusy(1);
    Submit(2, 10000);  // one batch running, its own: 1.25 x 1.5 x 400 = 750 ms, in time
    EXPECT_FALSE(Answered(2));
    Submit(3, 400);  // one queued ahead: 1.25 x (1 + 0.5 + 1) x 400 = 1250 ms > 400 ms
    ASSERT_TRUE(Answered(3)) << "not answered at submission";
    const RecognizeOutcome refused = WaitReply(3);
    EXPECT_EQ(refused.status.code(), StatusCode::kOverloaded);
    EXPECT_NE(refused.status.message().find("expected wait 1250 ms exceeds the remaining "
                                            "deadline 400 ms"),
              std::string::npos)
        << refused.status.message();
    EXPECT_NE(refused.status.message().find("retry later"), std::string::npos);
    EXPECT_EQ(recognizer_->depth(), 1u);  // only request 2 waits

    model_->Open(100);
    for (uint64_t id : {1u, 2u}) {
        const RecognizeOutcome served = WaitReply(id);
        EXPECT_TRUE(served.status.ok()) << id << ": " << served.status.ToString();
        EXPECT_EQ(served.matches.size(), 1u);
    }
}

TEST_F(RecognizerAdmission, WithoutAdmissionTheSameRequestWaitsAndTimesOut) {
    Start(/*gate_open=*/false, /*admission=*/false);
    recognizer_->service_time().Record(400);
    Submit(1, 2000);
    WaitWorkerBusy(1);
    Submit(2, 400);
    EXPECT_FALSE(Answered(2));
    clock_.Advance(500);
    model_->Open(0);
    EXPECT_EQ(WaitReply(2).status.code(), StatusCode::kTimeout);
    EXPECT_TRUE(WaitReply(1).status.ok());
}

TEST_F(RecognizerAdmission, AWorkerRefusesARequestWithLessTimeLeftThanABatch) {
    Start(/*gate_open=*/false);
    recognizer_->service_time().Record(400);
    Submit(1, 5000);
    WaitWorkerBusy(1);
    Submit(2, 1000);  // 750 ms expected: admitted
    EXPECT_FALSE(Answered(2));
    clock_.Advance(800);  // batch 1 takes 800 ms: the mean goes to 400 + 0.2 x 400 = 480
    model_->Open(0);
    EXPECT_TRUE(WaitReply(1).status.ok());
    const RecognizeOutcome late = WaitReply(2);  // 200 ms left < 480 ms a batch
    EXPECT_EQ(late.status.code(), StatusCode::kOverloaded);
    EXPECT_NE(late.status.message().find("remaining deadline 200 ms is shorter than the "
                                         "expected service time 480 ms"),
              std::string::npos)
        << late.status.message();
    // A batch refused whole halves the estimate, so a stale one cannot refuse every request.
    ExpectEstimate(240.0);
}

TEST_F(RecognizerAdmission, TheEstimateFollowsTheMeasuredBatches) {
    Start(/*gate_open=*/true);
    EXPECT_EQ(recognizer_->service_time().batch_ms(), 0.0);  // unknown: nothing refused
    model_->SetAdvance(100);
    Submit(1, 2000);
    EXPECT_TRUE(WaitReply(1).status.ok());
    ExpectEstimate(100.0);  // the first sets it
    model_->SetAdvance(150);
    Submit(2, 2000);
    EXPECT_TRUE(WaitReply(2).status.ok());
    ExpectEstimate(110.0);  // 100 + 0.2 x 50
}

TEST(ServiceTimeEstimate, MovesTowardsSamplesAndDampsASingleStall) {
    ServiceTimeEstimate e(0.2);
    EXPECT_EQ(e.batch_ms(), 0.0);
    e.Record(200);
    EXPECT_DOUBLE_EQ(e.batch_ms(), 200.0);
    e.Record(100);
    EXPECT_DOUBLE_EQ(e.batch_ms(), 180.0);
    e.Record(5000);  // counts as 2 x 180
    EXPECT_DOUBLE_EQ(e.batch_ms(), 216.0);
    for (int i = 0; i < 4; ++i) e.Record(1000);  // a lasting slow-down doubles it in four
    EXPECT_GT(e.batch_ms(), 2 * 216.0);
    for (int i = 0; i < 26; ++i) e.Record(1000);  // and is followed
    EXPECT_NEAR(e.batch_ms(), 1000.0, 2.0);
    e.Record(-1);  // ignored
    EXPECT_NEAR(e.batch_ms(), 1000.0, 2.0);
    e.Relax();
    EXPECT_NEAR(e.batch_ms(), 500.0, 1.0);
}

TEST(Admission, ExpectedWaitCountsRoundsOfBatchesAhead) {
    QueueState q;
    q.workers = 2;
    q.max_batch = 4;
    q.idle_workers = 1;
    EXPECT_DOUBLE_EQ(ExpectedWaitMs(q, 100), 100.0);  // its own batch
    q.ahead = 7;
    EXPECT_DOUBLE_EQ(ExpectedWaitMs(q, 100), 100.0);  // fits the first round
    q.ahead = 8;
    q.idle_workers = 0;
    EXPECT_DOUBLE_EQ(ExpectedWaitMs(q, 100), 250.0);  // one round ahead, half a running batch
    q.ahead = 20;
    EXPECT_DOUBLE_EQ(ExpectedWaitMs(q, 100), 350.0);
}

TEST(Admission, RefusesOnlyWhatCannotBeMet) {
    QueueState q;
    q.workers = 2;
    q.max_batch = 4;
    q.ahead = 16;
    // 1.25 x (2 + 0.5 + 1) x 200 = 875 ms
    EXPECT_TRUE(AdmitRequest(q, 200, 900).ok());
    const Status s = AdmitRequest(q, 200, 850);
    EXPECT_EQ(s.code(), StatusCode::kOverloaded);
    EXPECT_NE(s.message().find("expected wait 875 ms exceeds the remaining deadline 850 ms"),
              std::string::npos)
        << s.message();
    EXPECT_NE(s.message().find("16 queued ahead, 2 workers x batch 4, 200 ms a batch"),
              std::string::npos)
        << s.message();
    EXPECT_TRUE(AdmitRequest(q, 0, 1).ok());  // nothing measured yet
    q.ahead = 0;
    q.idle_workers = 1;
    EXPECT_TRUE(AdmitRequest(q, 10000, 100).ok());  // starts at once
    EXPECT_TRUE(AdmitAtWorker(200, 200, 0).ok());
    EXPECT_EQ(AdmitAtWorker(200, 199, 1800).code(), StatusCode::kOverloaded);
    EXPECT_TRUE(AdmitAtWorker(0, 1, 0).ok());
}

}  // namespace
}  // namespace coral::server
