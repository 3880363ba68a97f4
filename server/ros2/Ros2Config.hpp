#pragma once
// The `ros2:` section of coral-server's config (docs/ros2.md): which ROS 2 robots the server
// listens to over plain Fast DDS, their topic names, how their messages are paired, the frames,
// and how often each robot's current place is recognised. Off by default.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral::server::ros2 {

// The message type of the pose topic.
enum class PoseType { kOdometry, kPoseStamped };  // nav_msgs/Odometry, geometry_msgs/PoseStamped

struct Ros2Config {
    bool enabled = false;
    // ROS 2 namespaces of the robots ("/robot1"); robot id = the namespace without its leading
    // slash ("robot1"; "/fleet/r1" gives "fleet/r1").
    std::vector<std::string> robots;
    // Topic names relative to a robot's namespace.
    std::string cloud_topic = "points";             // sensor_msgs/PointCloud2 (LiDAR frame)
    std::string pose_topic = "odom";                // pose_type's message
    std::string image_topic = "image";              // sensor_msgs/Image
    std::string camera_info_topic = "camera_info";  // sensor_msgs/CameraInfo of that image
    PoseType pose_type = PoseType::kOdometry;
    double sync_tolerance_s = 0.05;  // [s] largest stamp difference of a cloud and its pose/image
    double query_period_s = 1.0;     // [s] each robot's current place is recognised this often
                                     // (0 = never: the server only integrates)
    int k = 5;                       // matches per query (1..100)
    // The camera's pose in the LiDAR frame (the extrinsic calibration).
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();
    // The LiDAR's pose in the frame the pose topic describes (Odometry's child_frame_id, or the
    // frame whose pose PoseStamped carries, e.g. base_link). Identity: it is the LiDAR's pose.
    Eigen::Isometry3d T_base_lidar = Eigen::Isometry3d::Identity();
    std::string map_frame = "map";  // header.frame_id of the published match poses
};

// "ros2: ..." problems as BAD_INPUT naming the key ("ros2.sync_tolerance_s must ...").
Status ValidateRos2Config(const Ros2Config& config);

// "/robot1" -> "robot1".
std::string RobotIdOf(const std::string& ros_namespace);
// The DDS topic of a ROS 2 topic in a namespace: ("/robot1", "points") -> "rt/robot1/points".
std::string DdsTopicOf(const std::string& ros_namespace, const std::string& relative_topic);

}  // namespace coral::server::ros2
