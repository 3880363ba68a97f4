#include "server/ros2/Ros2Config.hpp"

#include <cctype>
#include <cmath>
#include <set>

namespace coral::server::ros2 {

namespace {

constexpr size_t kMaxNameLength = 120;  // robot ids stay within kMaxIdLength (128)

// ROS 2 name tokens: [A-Za-z0-9_]+, not starting with a digit, separated by single slashes.
bool ValidTokens(const std::string& name, size_t from) {
    if (from >= name.size()) return false;
    bool token_start = true;
    for (size_t i = from; i < name.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(name[i]);
        if (c == '/') {
            if (token_start) return false;  // empty token ("//", leading or trailing slash)
            token_start = true;
            continue;
        }
        if (!std::isalnum(c) && c != '_') return false;
        if (token_start && std::isdigit(c)) return false;
        token_start = false;
    }
    return !token_start;
}

Status Bad(const std::string& message) { return Status::BadInput("ros2." + message); }

Status CheckPose(const Eigen::Isometry3d& T, const char* key) {
    if (!T.matrix().allFinite()) return Bad(std::string(key) + " must be finite");
    return Status::Ok();
}

}  // namespace

std::string RobotIdOf(const std::string& ros_namespace) {
    return ros_namespace.empty() || ros_namespace[0] != '/' ? ros_namespace
                                                            : ros_namespace.substr(1);
}

std::string DdsTopicOf(const std::string& ros_namespace, const std::string& relative_topic) {
    return "rt" + ros_namespace + "/" + relative_topic;
}

Status ValidateRos2Config(const Ros2Config& c) {
    if (c.enabled && c.robots.empty()) return Bad("robots must name at least one ROS 2 namespace");
    std::set<std::string> seen;
    for (const auto& ns : c.robots) {
        if (ns.size() > kMaxNameLength || ns.empty() || ns[0] != '/' || !ValidTokens(ns, 1)) {
            return Bad("robots: '" + ns.substr(0, 64) +
                       "' is not a ROS 2 namespace (/name[/name...], names of [A-Za-z0-9_] not "
                       "starting with a digit)");
        }
        if (!seen.insert(ns).second) return Bad("robots: '" + ns + "' is listed twice");
    }
    const std::pair<const char*, const std::string*> topics[] = {
        {"topics.cloud", &c.cloud_topic},
        {"topics.pose", &c.pose_topic},
        {"topics.image", &c.image_topic},
        {"topics.camera_info", &c.camera_info_topic}};
    std::set<std::string> names;
    for (const auto& [key, topic] : topics) {
        if (topic->size() > kMaxNameLength || !ValidTokens(*topic, 0)) {
            return Bad(std::string(key) + ": '" + topic->substr(0, 64) +
                       "' is not a relative ROS 2 topic name (name[/name...], no leading slash)");
        }
        if (!names.insert(*topic).second)
            return Bad(std::string(key) + ": '" + *topic + "' is used for two inputs");
    }
    if (!(c.sync_tolerance_s > 0 && c.sync_tolerance_s <= 10))
        return Bad("sync_tolerance_s must lie in (0, 10]");
    if (!(c.query_period_s == 0 || (c.query_period_s >= 0.01 && c.query_period_s <= 3600)))
        return Bad("query_period_s must be 0 (no queries) or lie in [0.01, 3600]");
    if (c.k < 1 || c.k > 100) return Bad("k must lie in 1..100");
    if (Status s = CheckPose(c.T_lidar_camera, "T_lidar_camera"); !s.ok()) return s;
    if (Status s = CheckPose(c.T_base_lidar, "T_base_lidar"); !s.ok()) return s;
    if (c.map_frame.empty() || c.map_frame.size() > kMaxNameLength)
        return Bad("map_frame must be a frame name");
    return Status::Ok();
}

}  // namespace coral::server::ros2
