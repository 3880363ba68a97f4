#pragma once
// The `ros2:` section of the server YAML (keys: docs/ros2.md):
//   ros2:
//     enabled: true
//     robots: [/robot1, /robot2]
//     topics: {cloud: points, pose: odom, image: image, camera_info: camera_info}
//     pose_type: odometry            # odometry | pose_stamped
//     sync_tolerance_s: 0.05
//     query_period_s: 1.0
//     k: 5
//     T_lidar_camera: {translation_m: [0, 0, 0], rotation_xyzw: [0, 0, 0, 1]}
//     T_base_lidar: {translation_m: [0, 0, 0], rotation_xyzw: [0, 0, 0, 1]}
//     map_frame: map
// Missing keys keep their defaults; unknown keys and bad values are errors naming the key.
#include "common/core/Status.hpp"
#include "server/ros2/Ros2Config.hpp"

namespace YAML {
class Node;
}

namespace coral::server::ros2 {

// The result is validated (ValidateRos2Config).
Result<Ros2Config> Ros2ConfigFromYaml(const YAML::Node& node);

}  // namespace coral::server::ros2
