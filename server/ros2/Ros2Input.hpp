#pragma once
// The ROS 2 side of coral-server's input (docs/ros2.md): per configured namespace, best-effort
// readers of the robot's cloud, pose, image and camera info topics under their ROS 2 names
// (rt/<ns>/<topic>, sensor_msgs::msg::dds_::PointCloud2_, ...). Each message is checked on
// arrival (a malformed one is logged, rate-limited, and dropped), clouds are paired with the
// pose and image nearest their stamps (StampPairer), and each pair becomes the coral
// CameraFrame + ScanWithPose the server's ingest path takes, with the configured extrinsics.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "coral.h"
#include "idl/dds/Participant.hpp"
#include "server/ros2/Ros2Config.hpp"

namespace coral::server::ros2 {

// Where paired data goes: the server's ingest (Server.cpp). `owner` stands for the robot as a
// session owner ("ros2:/robot1"): its topics may come from several ROS 2 processes
// (participants), so the namespace, not a participant, owns the robot's session.
struct Ros2Sinks {
    std::function<void(coral::msg::CameraFrame&&, const std::string& owner)> camera;
    std::function<void(coral::msg::ScanWithPose&&, const std::string& owner)> scan;
};

class Ros2Input {
  public:
    // Throws std::runtime_error when a reader cannot be created (start-up path).
    Ros2Input(const Ros2Config& config, dds::Participant& participant, Ros2Sinks sinks);
    ~Ros2Input();
    Ros2Input(const Ros2Input&) = delete;
    Ros2Input& operator=(const Ros2Input&) = delete;

    // The session owner standing for a namespace.
    static std::string OwnerOf(const std::string& ros_namespace) { return "ros2:" + ros_namespace; }

  private:
    struct Robot;
    const Ros2Sinks sinks_;
    std::vector<std::unique_ptr<Robot>> robots_;
};

}  // namespace coral::server::ros2
