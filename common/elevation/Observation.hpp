#pragma once
// Everything the network needs for one descriptor, built by the same code in the server, in
// build-map, eval and training: the elevation image of the accumulated scans, the latest camera
// image and the projection grid between them.
#include <opencv2/core.hpp>

#include "common/elevation/ElevationImage.hpp"
#include "common/elevation/Projection.hpp"

namespace coral {

struct PlaceObservation {
    ElevationImage elevation;
    // The same window sampled for registration (BuildGeometryImage): what a map stores as the
    // place's geometry and what a query is registered with. Empty when not asked for.
    ElevationImage geometry;
    cv::Mat image;  // camera image, BGR8, original size (empty = no camera)
    CameraIntrinsics intrinsics;
    Eigen::Isometry3d T_lidar_camera = Eigen::Isometry3d::Identity();
    ProjectionGrid projection;
    Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();  // pose at query time
    TimestampNs stamp = 0;
};

}  // namespace coral
