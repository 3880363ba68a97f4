#pragma once
// A simulated robot for replay and bench: streams a dataset run's camera frames and scans (with
// odometry poses where the run has them) at a fixed rate through a Client, querying every n-th
// frame, and scores the answers against the dataset's ground truth.
#include <CLI/CLI.hpp>
#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "client/Client.hpp"
#include "common/dataset/Dataset.hpp"

namespace coral::clienttool {

struct StreamOptions {
    double rate_hz = 10.0;      // frames per second (0 = as fast as possible)
    int query_every = 1;        // query after every n-th frame
    int queries_per_frame = 1;  // queries sent at once after such a frame (load tests)
    int k = 5;
    int timeout_ms = 2000;     // a query without a reply by then counts as lost
    bool odometry = true;      // send the drifting odometry poses when the run has them
    double positive_m = 25.0;  // a top-1 place this close to the true position is a hit
};

// --query-every, --queries-per-frame, --k, --timeout-ms, --positive-m (replay and bench).
void AddStreamOptions(CLI::App* sub, StreamOptions& options);

// Frames of one run, read lazily from disk or all preloaded (bench: disk reads must not
// disturb the timing).
class FrameSource {
  public:
    static Result<std::shared_ptr<FrameSource>> Open(const std::string& dataset_dir,
                                                     const std::string& run, bool preload,
                                                     int max_frames);
    int size() const { return static_cast<int>(indices_.size()); }
    Result<Frame> Get(int i) const;  // i in [0, size())
    const std::string& run() const { return run_; }
    const std::vector<Eigen::Isometry3d>& ground_truth() const { return truth_; }

  private:
    std::shared_ptr<Dataset> dataset_;
    std::string run_;
    std::vector<int> indices_;
    std::vector<Frame> preloaded_;
    std::vector<Eigen::Isometry3d> truth_;
};

struct QueryRecord {
    std::string robot;
    int frame = 0;
    double sent_s = 0.0;  // when it was sent, seconds after the robot's first frame
    RecognizeResult result;
    bool has_positive = false;  // a map place lies within positive_m (true when unknown)
    bool hit = false;           // top-1 within positive_m of the true position
    Eigen::Vector3d truth = Eigen::Vector3d::Zero();  // the frame's ground-truth position
};

// Positions of the map's places, read from the map file (optional) to skip queries that have
// no true match in the map when computing recall.
using PlacePositions = std::vector<Eigen::Vector3d>;
Result<PlacePositions> ReadPlacePositions(const std::string& map_path);

// Streams frames [first, first + count) (wrapping around the run) as `robot`; stops early when
// *stop becomes true. Stamps increase by the frame spacing of the run, never repeat.
std::vector<QueryRecord> StreamRobot(Client& client, const FrameSource& frames,
                                     const std::string& robot, int first, int count,
                                     const StreamOptions& options, const PlacePositions* places,
                                     const std::atomic<bool>* stop, bool progress);

// sent, answered, lost, timeouts, errors, latency_ms {p50, p90, p99, max}, server breakdown,
// recall_at_1, map_versions.
nlohmann::json Summarize(const std::vector<QueryRecord>& records);

}  // namespace coral::clienttool
