#include "server/ElevationSource.hpp"

#include "common/eval/RunDescriptors.hpp"

namespace coral::server {

namespace {

class ElevationSource : public ObservationSource {
  public:
    explicit ElevationSource(const ObservationConfig& config) : builder_(config) {}

    Status AddScan(PointView cloud, const Eigen::Isometry3d& T_world_lidar, TimestampNs stamp,
                   const PoseCovariance* covariance) override {
        std::optional<PoseCovariance> cov;
        if (covariance) cov = *covariance;
        return builder_.AddScan(cloud, T_world_lidar, stamp, cov);
    }
    Status SetCamera(const cv::Mat& image, const CameraIntrinsics& intrinsics,
                     const Eigen::Isometry3d& T_lidar_camera, TimestampNs stamp) override {
        return builder_.SetCamera(image, intrinsics, T_lidar_camera, stamp);
    }
    cv::Mat PrepareCamera(const cv::Mat& image, const CameraIntrinsics& intrinsics) const override {
        return builder_.PrepareCamera(image, intrinsics);
    }
    cv::Mat Camera() const override { return builder_.camera_image(); }
    Result<PlaceObservation> Build() const override { return builder_.Build(); }
    void Reset() override { builder_.Reset(); }

  private:
    ObservationBuilder builder_;
};

}  // namespace

Result<ObservationSourceFactory> MakeElevationSourceFactory(const ServerConfig& config,
                                                            const ModelInfo& model) {
    // The model fixes the image geometry it was trained on; the rest comes from the config.
    ObservationConfig c = ObservationConfigForModel(config.elevation, model);
    if (Status s = c.Validate(); !s.ok())
        return Status::BadInput("elevation config: " + s.message());
    return ObservationSourceFactory([c] { return std::make_unique<ElevationSource>(c); });
}

}  // namespace coral::server
