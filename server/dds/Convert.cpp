#include "server/dds/Convert.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "idl/convert/MsgConvert.hpp"
#include "idl/convert/StatusConvert.hpp"
#include "server/RequestValidator.hpp"

namespace coral::server {

namespace {

// A sensor message's robot id and stamp.
Status CheckSensorHeader(const std::string& robot_id, const builtin_interfaces::msg::Time& stamp,
                         const char* what) {
    if (Status s = ValidateId(robot_id, "robot_id"); !s.ok()) return s;
    if (msgconv::TimeFromMsg(stamp) <= 0)
        return Status::BadInput(std::string("header.stamp of the ") + what + " must be positive");
    return Status::Ok();
}

// Everything of a scan but its cloud; the pose goes to *pose.
Status CheckScanFields(const coral::msg::ScanWithPose& msg, Eigen::Isometry3d* pose) {
    if (Status s = CheckSensorHeader(msg.robot_id(), msg.header().stamp(), "scan"); !s.ok())
        return s;
    auto T = msgconv::PoseFromMsg(msg.T_world_lidar());
    if (!T.ok()) return Status::BadInput("T_world_lidar: " + T.status().message());
    if (msg.has_covariance()) {
        if (Status s = ValidateCovariance(msg.pose_covariance()); !s.ok()) return s;
    }
    *pose = *T;
    return Status::Ok();
}

// A camera frame's calibration: intrinsics for the image's size and the extrinsics.
Status CheckCameraCalibration(const coral::msg::CameraFrame& msg, CameraIntrinsics* intrinsics,
                              Eigen::Isometry3d* T_lidar_camera) {
    auto k = msgconv::IntrinsicsFromMsg(msg.camera_info());
    if (!k.ok()) return k.status();
    if (k->width != static_cast<int>(msg.image().width()) ||
        k->height != static_cast<int>(msg.image().height())) {
        return Status::BadInput("camera info is for " + std::to_string(k->width) + "x" +
                                std::to_string(k->height) + " but the image is " +
                                std::to_string(msg.image().width()) + "x" +
                                std::to_string(msg.image().height()));
    }
    auto T = msgconv::PoseFromMsg(msg.T_lidar_camera());
    if (!T.ok()) return Status::BadInput("T_lidar_camera: " + T.status().message());
    *intrinsics = std::move(k).value();
    *T_lidar_camera = *T;
    return Status::Ok();
}

}  // namespace

Status CheckScanMsg(const coral::msg::ScanWithPose& msg) {
    Eigen::Isometry3d pose;
    if (Status s = CheckScanFields(msg, &pose); !s.ok()) return s;
    return msgconv::CheckCloudMsg(msg.cloud());
}

Status CheckCameraMsg(const coral::msg::CameraFrame& msg) {
    if (Status s = CheckSensorHeader(msg.robot_id(), msg.header().stamp(), "camera frame"); !s.ok())
        return s;
    if (Status s = msgconv::CheckImageMsg(msg.image()); !s.ok()) return s;
    CameraIntrinsics intrinsics;
    Eigen::Isometry3d pose;
    return CheckCameraCalibration(msg, &intrinsics, &pose);
}

Result<ScanInput> ScanFromMsg(const coral::msg::ScanWithPose& msg) {
    ScanInput in;
    if (Status s = CheckScanFields(msg, &in.T_world_lidar); !s.ok()) return s;
    in.robot_id = msg.robot_id();
    in.stamp = msgconv::TimeFromMsg(msg.header().stamp());
    if (msg.has_covariance()) {
        PoseCovariance cov;
        for (int i = 0; i < 36; ++i) cov(i / 6, i % 6) = msg.pose_covariance()[i];
        in.covariance = cov;
    }
    // The usual layout is read in place; others are converted (both check it, CheckCloudMsg).
    auto view = msgconv::CloudViewOfMsg(msg.cloud());
    if (!view.ok()) return view.status();
    in.in_message = *view;
    if (!in.in_message) {
        auto cloud = msgconv::CloudFromMsg(msg.cloud());
        if (!cloud.ok()) return cloud.status();
        in.converted = std::move(cloud).value();
    }
    const PointView points = in.points();
    const bool any_finite = std::any_of(points.begin(), points.end(), [](const LidarPoint& p) {
        return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
    });
    if (!any_finite) return Status::BadInput("scan has no finite points");
    return in;
}

Result<CameraInput> CameraFromMsg(const coral::msg::CameraFrame& msg) {
    if (Status s = CheckSensorHeader(msg.robot_id(), msg.header().stamp(), "camera frame"); !s.ok())
        return s;
    auto image = msgconv::ImageFromMsg(msg.image());  // checks it (CheckImageMsg)
    if (!image.ok()) return image.status();
    CameraInput in;
    if (Status s = CheckCameraCalibration(msg, &in.intrinsics, &in.T_lidar_camera); !s.ok())
        return s;
    in.robot_id = msg.robot_id();
    in.stamp = msgconv::TimeFromMsg(msg.header().stamp());
    const std::string& enc = msg.image().encoding();
    cv::Mat bgr;
    if (enc == "bgr8")
        bgr = *image;
    else if (enc == "rgb8")
        cv::cvtColor(*image, bgr, cv::COLOR_RGB2BGR);
    else if (enc == "rgba8")
        cv::cvtColor(*image, bgr, cv::COLOR_RGBA2BGR);
    else if (enc == "bgra8")
        cv::cvtColor(*image, bgr, cv::COLOR_BGRA2BGR);
    else if (enc == "mono8")
        cv::cvtColor(*image, bgr, cv::COLOR_GRAY2BGR);
    else if (enc == "mono16") {
        cv::Mat grey;
        image->convertTo(grey, CV_8U, 1.0 / 256.0);
        cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    } else {
        return Status::BadInput("unsupported camera encoding " + enc);
    }
    in.image = bgr;
    return in;
}

RecognizeJob JobFromMsg(const coral::msg::RecognizeRequest& msg, int default_deadline_ms) {
    RecognizeJob job;
    job.client_id = msg.client_id();
    job.request_id = msg.request_id();
    job.robot_id = msg.robot_id();
    job.k = static_cast<int>(msg.k());
    job.min_scan_stamp = msgconv::TimeFromMsg(msg.min_scan_stamp());
    job.min_camera_stamp = msgconv::TimeFromMsg(msg.min_camera_stamp());
    job.received = SteadyClock::now();
    const int deadline_ms =
        msg.deadline_ms() > 0 ? static_cast<int>(msg.deadline_ms()) : default_deadline_ms;
    job.deadline = job.received + std::chrono::milliseconds(deadline_ms);
    return job;
}

void FillRecognizeReply(const RecognizeJob& job, const RecognizeOutcome& outcome,
                        coral::msg::RecognizeReply& reply) {
    reply.client_id(job.client_id);
    reply.request_id(job.request_id);
    reply.robot_id(job.robot_id);
    reply.status(msgconv::StatusCodeToMsg(outcome.status.code()));
    reply.message(outcome.status.message());
    reply.map_version(outcome.map_version);
    std::vector<coral::msg::PlaceMatch> matches;
    for (const MatchResult& m : outcome.matches) {
        coral::msg::PlaceMatch pm;
        pm.place_id(static_cast<uint32_t>(m.place_id));
        pm.distance(m.distance);
        pm.confidence(m.confidence);
        pm.accepted(m.accepted);
        pm.T_world_place(msgconv::PoseToMsg(m.T_world_place));
        pm.source_run(m.source_run);
        pm.source_frame(static_cast<uint32_t>(m.source_frame));
        pm.T_place_query(msgconv::PoseToMsg(m.T_place_query));
        pm.verified(m.verified);
        matches.push_back(std::move(pm));
    }
    reply.matches(std::move(matches));
    coral::msg::Timing t;
    t.queue_ms(outcome.timing.queue_ms);
    t.elevation_ms(outcome.timing.elevation_ms);
    t.network_ms(outcome.timing.network_ms);
    t.search_ms(outcome.timing.search_ms);
    t.total_ms(outcome.timing.total_ms);
    t.batch_size(static_cast<uint32_t>(outcome.timing.batch_size));
    t.verify_ms(outcome.timing.verify_ms);
    reply.timing(t);
}

}  // namespace coral::server
