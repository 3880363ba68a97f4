model: models/coral-lite.coral
ros2:
  enabled: true
  robots: [/robot1, /fleet/robot_2]
  topics: {cloud: points, pose: odom, image: camera/image_raw, camera_info: camera/camera_info}
  pose_type: pose_stamped
  sync_tolerance_s: 0.05
  query_period_s: 0.5
  k: 5
  T_lidar_camera: {translation_m: [0.1, 0, -0.2], rotation_xyzw: [-0.5, 0.5, -0.5, 0.5]}
  T_base_lidar: {translation_m: [0.5, 0, 1.2], rotation_xyzw: [0, 0, 0, 1]}
  map_frame: map
