// The smallest robot-side program: publish a LiDAR scan (pcl) with its odometry pose and a
// camera frame (cv::Mat) to coral-server, then ask where we are.
//   coral_client_example [domain]
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <iostream>
#include <opencv2/core.hpp>

#include "client/Client.hpp"

int main(int argc, char** argv) {
    coral::ClientConfig config;
    config.domain = argc > 1 ? std::atoi(argv[1]) : 0;
    coral::Client client(config);
    if (!client.WaitForServer(std::chrono::seconds(5))) {
        std::cerr << "no coral-server on domain " << config.domain << "\n";
        return 1;
    }

    // A ring of points around the robot standing in for a LiDAR scan, in the LiDAR frame.
    pcl::PointCloud<pcl::PointXYZI> cloud;
    for (int i = 0; i < 3600; ++i) {
        pcl::PointXYZI p;
        const double a = i * M_PI / 1800.0;
        p.x = static_cast<float>(10.0 * std::cos(a));
        p.y = static_cast<float>(10.0 * std::sin(a));
        p.z = static_cast<float>(-1.7 + 0.5 * std::sin(4 * a));
        p.intensity = 0.5f;
        cloud.push_back(p);
    }
    const Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
    const coral::TimestampNs stamp = 1000000000;

    cv::Mat image(480, 640, CV_8UC3, cv::Scalar(90, 120, 150));  // BGR
    coral::CameraIntrinsics intrinsics;
    intrinsics.width = 640;
    intrinsics.height = 480;
    intrinsics.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();
    T_lidar_camera.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera z forward = LiDAR x

    if (auto s = client.PublishCamera("example-robot", image, intrinsics, T_lidar_camera, stamp);
        !s.ok()) {
        std::cerr << s.ToString() << "\n";
        return 1;
    }
    if (auto s = client.PublishScan("example-robot", cloud, T_world_lidar, stamp); !s.ok()) {
        std::cerr << s.ToString() << "\n";
        return 1;
    }
    // The reply waits until the server has integrated the scan above (read-your-writes).
    const coral::RecognizeResult r =
        client.Recognize("example-robot", 3, std::chrono::seconds(5)).get();
    std::cout << r.status.ToString() << ", map version " << r.map_version << ", " << r.latency_ms
              << " ms\n";
    for (const auto& m : r.matches) {
        std::cout << "  place " << m.place_id << " run " << m.source_run << " frame "
                  << m.source_frame << " distance " << m.distance << "\n";
    }
    return r.status.ok() ? 0 : 2;
}
