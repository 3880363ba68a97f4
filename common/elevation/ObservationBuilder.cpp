#include "common/elevation/ObservationBuilder.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace coral {

namespace {
// Farthest window corner from the LiDAR; the robot sits in the map's centre cell.
double WindowReach(const ElevationImageConfig& image) {
    const double depth =
        image.forward ? image.rows * image.cell_size_m : 0.5 * image.rows * image.cell_size_m;
    const double half_width = 0.5 * image.cols * image.cell_size_m;
    return std::hypot(depth, half_width);
}
}  // namespace

Status ObservationConfig::Validate() const {
    Status st = map.Validate();
    if (!st.ok()) return st;
    st = image.Validate();
    if (!st.ok()) return st;
    if ((camera_width == 0) != (camera_height == 0) || camera_width < 0 || camera_height < 0 ||
        camera_width > 4096 || camera_height > 4096)
        return Status::BadInput(
            "elevation config: camera_width and camera_height are both 0 (frames kept as sent) "
            "or both in 1..4096");
    const double reach = WindowReach(image);
    const double map_half = 0.5 * map.size_cells * map.cell_size_m - map.cell_size_m;
    if (reach > map_half)
        return Status::BadInput("elevation config: the image window reaches " +
                                std::to_string(reach) + " m from the LiDAR but the map only " +
                                std::to_string(map_half) + " m; raise map.size_cells (at least " +
                                std::to_string(MapCellsForWindow()) + ")");
    return Status::Ok();
}

int ObservationConfig::MapCellsForWindow() const {
    // reach <= size / 2 * cell - cell  <=>  size >= 2 (reach / cell + 1)
    const int n = static_cast<int>(std::ceil(2.0 * (WindowReach(image) / map.cell_size_m + 1.0)));
    return n + (n % 2);
}

void ObservationConfig::GrowMapToWindow() {
    if (!(map.cell_size_m > 0.0) || !image.Validate().ok()) return;
    map.size_cells = std::max(map.size_cells, MapCellsForWindow());
}

ObservationBuilder::ObservationBuilder(const ObservationConfig& config)
    : config_(config), map_((ThrowIfError(config.Validate()), config.map)) {}

Status ObservationBuilder::AddScan(PointView cloud, const Eigen::Isometry3d& T_world_lidar,
                                   TimestampNs stamp,
                                   const std::optional<PoseCovariance>& covariance) {
    Result<ScanReport> report = map_.Integrate(cloud, T_world_lidar, stamp, covariance);
    if (!report.ok()) return report.status();
    last_report_ = std::move(report).value();
    return Status::Ok();
}

bool ObservationBuilder::DownscalesCamera() const {
    return config_.camera_width > 0 && config_.camera_height > 0;
}

cv::Mat ObservationBuilder::PrepareCamera(const cv::Mat& image_bgr,
                                          const CameraIntrinsics& intrinsics) const {
    if (!DownscalesCamera() || image_bgr.empty() || image_bgr.type() != CV_8UC3 ||
        image_bgr.cols != intrinsics.width || image_bgr.rows != intrinsics.height)
        return image_bgr;
    const cv::Size size(config_.camera_width, config_.camera_height);
    if (image_bgr.size() == size) return image_bgr;
    cv::Mat out;
    cv::resize(image_bgr, out, size, 0, 0, cv::INTER_AREA);
    return out;
}

Status ObservationBuilder::SetCamera(const cv::Mat& image_bgr, const CameraIntrinsics& intrinsics,
                                     const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp) {
    if (image_bgr.empty() || image_bgr.type() != CV_8UC3)
        return Status::BadInput("camera image must be a non-empty 8-bit 3-channel (BGR) image");
    const bool prepared = DownscalesCamera() && image_bgr.cols == config_.camera_width &&
                          image_bgr.rows == config_.camera_height;
    if (!prepared && (image_bgr.cols != intrinsics.width || image_bgr.rows != intrinsics.height))
        return Status::BadInput("camera image is " + std::to_string(image_bgr.cols) + "x" +
                                std::to_string(image_bgr.rows) + " but the intrinsics say " +
                                std::to_string(intrinsics.width) + "x" +
                                std::to_string(intrinsics.height));
    const Eigen::Matrix3d& K = intrinsics.K;
    if (!K.allFinite() || !(K(0, 0) > 0) || !(K(1, 1) > 0))
        return Status::BadInput("camera intrinsics need finite K with fx, fy > 0");
    if (!T_lidar_camera.matrix().allFinite())
        return Status::BadInput("LiDAR-camera extrinsics have non-finite values");
    image_ = PrepareCamera(image_bgr, intrinsics);
    intrinsics_ = intrinsics;
    T_lidar_camera_ = T_lidar_camera;
    camera_stamp_ = stamp;
    return Status::Ok();
}

void ObservationBuilder::ClearCamera() {
    image_.release();
    intrinsics_ = CameraIntrinsics{};
    camera_stamp_ = 0;
}

void ObservationBuilder::Reset() {
    map_.Reset();
    last_report_ = ScanReport{};
    ClearCamera();
}

Result<PlaceObservation> ObservationBuilder::Build() const {
    if (map_.empty()) return Status::NotReady("no LiDAR scan has been added yet");
    PlaceObservation obs;
    obs.T_world_lidar = map_.last_pose();
    obs.stamp = map_.last_stamp();
    obs.elevation = BuildElevationImage(map_, obs.T_world_lidar, config_.image);
    if (config_.geometry) obs.geometry = BuildGeometryImage(map_, obs.T_world_lidar, config_.image);
    obs.image = image_;
    obs.intrinsics = intrinsics_;
    obs.T_lidar_camera = T_lidar_camera_;
    obs.projection = ComputeProjection(obs.elevation, intrinsics_, T_lidar_camera_);
    return obs;
}

}  // namespace coral
