#pragma once
// The work items of the server, free of generated DDS types: a recognise request being served
// and what it produced. The sample identity travels with the job so that the reply can carry
// it as related_sample_identity (FACTS.md section 5).
#include <fastrtps/rtps/common/SampleIdentity.h>

#include <memory>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/core/Types.hpp"
#include "common/net/DescriptorModel.hpp"
#include "server/Session.hpp"

namespace coral::server {

struct RecognizeJob {
    std::string client_id;
    uint64_t request_id = 0;
    std::string robot_id;
    int k = 1;
    TimestampNs min_scan_stamp = 0;
    TimestampNs min_camera_stamp = 0;
    eprosima::fastrtps::rtps::SampleIdentity identity;
    SteadyClock::time_point received;
    SteadyClock::time_point deadline;  // work must start before this
    // Read-your-writes: the longest the request may wait (parked, not holding a worker) for
    // the robot's named scan / frame; set when a worker first sees it.
    SteadyClock::time_point sync_until{};
    bool answered = false;    // set by the worker once the reply went out
    uint64_t wake_count = 0;  // the recognizer's wake-ups when its data was last looked at
    // The camera's share of the descriptor, made while the request waited for its robot's
    // scan (RecognizerConfig::camera_ahead); null when not made.
    std::shared_ptr<const CameraFeatures> camera;
    bool camera_tried = false;  // the worker looked at it with the frame there
};

struct MatchResult {
    int place_id = -1;
    float distance = 0.f;
    float confidence = 0.f;
    bool accepted = false;
    Eigen::Isometry3d T_world_place = Eigen::Isometry3d::Identity();
    std::string source_run;
    int source_frame = 0;
    // Registration (PlaceVerifier): the query's LiDAR pose in the place's LiDAR frame, whether
    // the overlap was verified, and the registration score (overlap x inlier share).
    Eigen::Isometry3d T_place_query = Eigen::Isometry3d::Identity();
    bool verified = false;
    float registration_score = 0.f;
};

struct TimingBreakdown {
    float queue_ms = 0.f;
    float elevation_ms = 0.f;
    float network_ms = 0.f;
    float search_ms = 0.f;
    float total_ms = 0.f;
    int batch_size = 0;
    float verify_ms = 0.f;  // registering the best matches (PlaceVerifier)
};

struct RecognizeOutcome {
    Status status;
    std::vector<MatchResult> matches;
    uint64_t map_version = 0;
    TimingBreakdown timing;
};

}  // namespace coral::server
