#pragma once
// Everything coral-server is configured with; filled from YAML in ServerYaml.cpp only.
#include <optional>
#include <string>
#include <vector>

#include "common/elevation/ObservationBuilder.hpp"
#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/registration/Verification.hpp"
#include "idl/dds/DdsConfig.hpp"
#include "server/ros2/Ros2Config.hpp"

namespace coral::server {

struct QueueConfig {
    int worker_threads = 1;          // recognition workers (each runs batched network calls)
    int max_batch = 4;               // requests popped and embedded together
    int capacity = 32;               // queued recognise requests; beyond: OVERLOADED
    int default_deadline_ms = 2000;  // when the request's deadline_ms is 0
    int max_deadline_ms = 60000;
    int sync_wait_ms = 500;    // longest wait for a scan/camera named by min_*_stamp
    int map_op_capacity = 16;  // queued map requests; beyond: OVERLOADED
    // Answer OVERLOADED at once when the expected wait (queue ahead, workers, max_batch, the
    // measured time of a batch) exceeds a request's deadline (docs/reliability.md).
    bool admission = true;
    // The network's camera share run while a request waits for its robot's scan (the frame
    // usually lands first): off the query's path (docs/service.md).
    bool camera_ahead = true;
};

struct SessionConfig {
    int max_robots = 16;               // sessions beyond this are refused (scans dropped, logged)
    int max_per_participant = 8;       // robot ids one DDS participant may publish for
    double probation_s = 10.0;         // a full table lets a newcomer displace a session that
                                       // answered no query in this long (the quietest one)
    double timeout_s = 60.0;           // a session with no scan or camera for this long expires
    int ingest_threads = 2;            // a robot's scans on one thread, its frames on the next
    int ingest_queue_per_robot = 32;   // pending scans+frames per robot; its oldest dropped
    int ingest_queue_per_thread = 64;  // pending per ingest thread; the longest queue drops
    double max_future_s = 86400.0;     // stamps further ahead of the server's clock are refused
    double restart_back_s = 10.0;      // a stamp this much before the robot's previous one
                                       // starts its session over (a restarted clock); a smaller
                                       // step back is refused
};

// The `verification:` section: how many of the best matches are registered and the thresholds
// of the decision (common/registration/Verification.hpp).
struct VerificationSection {
    int verify_k = 5;
    // Registration stops once this many matches are verified (0 = all verify_k registered).
    int stop_after_verified = 1;
    VerificationConfig thresholds;
    // thresholds.min_score from the config; unset: the model's calibrated verify_min_score.
    std::optional<double> min_score;
};

// The `security:` section (docs/security.md): DDS Security for the server's participant and the
// identities map operations other than INFO need.
struct SecuritySection {
    dds::SecurityConfig dds;  // enabled, enclave or explicit files
    // RFC 2253 subjects ("CN=coral-admin,O=CORAL") that may LOAD, SAVE and ADD_CURRENT.
    std::vector<std::string> admin_subjects;
};

struct ServerConfig {
    std::string server_id = "coral-server";
    int domain = 0;
    std::string topic_prefix = "coral";
    dds::TransportConfig transport;  // also names the optional XML profile
    // DDS partitions of every coral reader and writer (dds.partitions; docs/fleet.md): a server
    // owning a region of a fleet's map. Empty = the default partition.
    std::vector<std::string> partitions;
    SecuritySection security;  // off by default
    std::string model_path;
    int model_threads = 0;  // libtorch intra-op threads (0 = libtorch's default)
    // fp32, or bf16: the network's convolution streams in bfloat16 (needs AVX512-BF16; checked
    // against fp32 at load, server/ModelLoad.hpp).
    std::string model_precision = "fp32";
    std::string map_path;  // loaded at start-up (not subject to allowed_map_dirs)
    uint64_t map_max_bytes = kDefaultMaxMapBytes;  // largest map / index file a LOAD reads
    std::vector<std::string> allowed_map_dirs;     // LOAD/SAVE paths must lie inside one of these
    // Map operations remote clients may request; the authorisation hook enforces this list.
    std::vector<std::string> map_operations = {"load", "save", "add_current", "info"};
    IndexConfig index;
    ObservationConfig elevation;  // elevation map and image (the `elevation:` section)
    QueueConfig queue;
    SessionConfig sessions;
    VerificationSection verification;
    ros2::Ros2Config ros2;  // ROS 2 input mode (docs/ros2.md), off by default
    double status_period_s = 1.0;
    // At start-up every ingest and recognition thread first does its work once on a synthetic
    // robot (server/ThreadWarmUp.hpp), so that no robot's first query pays for it.
    bool warm_up_threads = true;
    std::string log_level = "info";  // trace, debug, info, warn, error
};

// Reads a YAML file; unknown keys and out-of-range values are errors naming the key.
Result<ServerConfig> LoadServerConfig(const std::string& path);
// Checks ranges and consistency (used after command-line overrides too).
Status ValidateServerConfig(const ServerConfig& config);

}  // namespace coral::server
