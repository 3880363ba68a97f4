#pragma once
// libcoral_client: what a robot (or a test script) links to talk to coral-server over DDS.
// Thread-safe; several Clients per process work (each is its own DDS participant). No DDS types
// in this header: requests go out as RecognizeRequest/MapRequest and replies are matched back by
// sample identity and request id.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <chrono>
#include <future>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "client/Regions.hpp"
#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "idl/dds/DdsConfig.hpp"

namespace coral {

struct ClientConfig {
    int domain = 0;
    std::string topic_prefix = "coral";
    dds::TransportConfig transport;
    // DDS Security identity (docs/security.md); off by default. With it on, an endpoint the
    // identity's permissions deny is left out: calls that need it return DENIED.
    dds::SecurityConfig security;
    std::string client_id;  // empty = "<host>-<pid>-<n>"
    // Fleets (docs/fleet.md): DDS partitions this client always addresses (empty and no regions:
    // the default partition, one server), and a region table by which the pose of the latest
    // published scan adds partitions. Until the first scan, and off the table, every partition
    // is addressed. A recognise request sent to several servers waits for one reply per
    // addressed (and matched) server, up to its timeout, and merges them (MergeReplies).
    std::vector<std::string> partitions;
    RegionTable regions;
    // After switching partitions, the longest wait for the new servers' readers to match before
    // a sample is written (a sample written earlier would miss them) [ms].
    int partition_match_wait_ms = 2000;
};

struct PlaceMatchResult {
    int place_id = -1;
    float distance = 0.f;
    float confidence = 0.f;  // 0..1 (0 when the model is uncalibrated)
    bool accepted = false;
    Eigen::Isometry3d T_world_place = Eigen::Isometry3d::Identity();
    std::string source_run;
    int source_frame = 0;
    // The query's LiDAR pose in the place's LiDAR frame from registration (identity when the
    // place was not registered), and whether the overlap was verified geometrically.
    Eigen::Isometry3d T_place_query = Eigen::Isometry3d::Identity();
    bool verified = false;
    // The server that answered: its server_id (from its ServerStatus), or its participant's
    // GUID prefix before its first status arrived.
    std::string server_id;
    // Where the query is in the map frame: T_world_place * T_place_query.
    Eigen::Isometry3d T_world_query() const { return T_world_place * T_place_query; }
};

// The server's own timing of a request [ms].
struct ServerTiming {
    float queue_ms = 0.f, elevation_ms = 0.f, network_ms = 0.f, search_ms = 0.f, total_ms = 0.f;
    int batch_size = 0;
    float verify_ms = 0.f;  // registering the best matches
};

struct RecognizeResult {
    coral::Status status;  // TIMEOUT with "no reply" when nothing came back in time
    bool replied = false;  // false: the client gave up waiting (a lost request)
    uint64_t request_id = 0;
    std::vector<PlaceMatchResult> matches;
    uint64_t map_version = 0;
    ServerTiming server;
    double latency_ms = 0.0;           // request written to reply received, end to end
    std::vector<std::string> servers;  // who answered (server ids), several after a merge
};

struct MapResult {
    coral::Status status;
    bool replied = false;
    uint64_t map_version = 0;
    uint32_t num_places = 0;
    std::string model_fingerprint;
    std::string map_path;
};

struct ServerStatusInfo {
    std::string server_id;
    double uptime_s = 0.0;
    uint64_t map_version = 0;
    uint32_t num_places = 0;
    std::string model_fingerprint;
    std::vector<std::string> robots;
    uint32_t queue_depth = 0, queue_capacity = 0;
    float p50_ms = 0.f, p90_ms = 0.f, p99_ms = 0.f, max_ms = 0.f;
    uint32_t latency_count = 0;
    uint64_t requests_total = 0, rejected_total = 0;
    uint32_t max_deadline_ms = 0;  // the server's queue.max_deadline_ms
    std::chrono::steady_clock::time_point received;
};

class Client {
  public:
    // Creates the DDS participant and endpoints; throws std::runtime_error if DDS cannot start.
    explicit Client(const ClientConfig& config = {});
    ~Client();
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;

    const std::string& client_id() const;
    // The DDS partitions requests and sensor data go to now (empty = the default partition).
    std::vector<std::string> partitions() const;
    // The newest ServerStatus of every server heard from, one per server id; at most
    // kMaxKnownServers: beyond that the one heard from longest ago is forgotten.
    std::vector<ServerStatusInfo> Servers() const;
    static constexpr size_t kMaxKnownServers = 256;
    // True once a server's request readers and reply writers are matched and its first
    // ServerStatus has arrived (or false at timeout). Endpoints this identity may not have
    // (security permissions) are not waited for.
    bool WaitForServer(std::chrono::milliseconds timeout);

    // Sensor data for robot `robot`. Later Recognize calls on this client wait until the
    // server has integrated what this client published (read-your-writes).
    coral::Status PublishScan(const std::string& robot,
                              const pcl::PointCloud<pcl::PointXYZI>& cloud,
                              const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                              const PoseCovariance* covariance = nullptr);
    coral::Status PublishScan(const std::string& robot, const LidarCloud& cloud,
                              const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                              const PoseCovariance* covariance = nullptr);
    // image: CV_8UC3 is taken as BGR (bgr8), CV_8UC1 mono8, CV_16UC1 mono16, CV_8UC4 bgra8.
    coral::Status PublishCamera(const std::string& robot, const cv::Mat& image,
                                const CameraIntrinsics& intrinsics,
                                const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp);

    // Top-k places for the robot's current observation. The future always becomes ready: with
    // the server's reply, or with TIMEOUT (replied = false) once `timeout` has passed (any
    // timeout, milliseconds::max() included). The request's server-side deadline is the timeout,
    // capped at the server's max_deadline_ms (from its ServerStatus; 60 s before one arrived).
    std::future<RecognizeResult> Recognize(const std::string& robot, int k,
                                           std::chrono::milliseconds timeout);
    std::future<MapResult> LoadMap(const std::string& path, std::chrono::milliseconds timeout);
    std::future<MapResult> SaveMap(const std::string& path, std::chrono::milliseconds timeout);
    std::future<MapResult> AddCurrentPlace(const std::string& robot,
                                           std::chrono::milliseconds timeout);
    std::future<MapResult> MapInfo(std::chrono::milliseconds timeout);
    // The newest ServerStatus, waiting up to `timeout` for one if none has arrived yet.
    Result<ServerStatusInfo> Status(std::chrono::milliseconds timeout);

    // For tests and fuzzing: sends a recognise request with raw field values (k, deadline).
    std::future<RecognizeResult> RecognizeRaw(const std::string& robot, uint32_t k,
                                              uint32_t deadline_ms,
                                              std::chrono::milliseconds timeout);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace coral
