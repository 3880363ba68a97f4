#include "server/ros2/Ros2Input.hpp"

#include <atomic>
#include <mutex>
#include <optional>

#include "idl/convert/MsgConvert.hpp"
#include "ros2PubSubTypes.h"
#include "server/ros2/StampPairer.hpp"

namespace coral::server::ros2 {

namespace {

namespace sm = sensor_msgs::msg;

// Logs the 1st, 2nd, 4th, 8th ... occurrence (as Server.cpp), so a misbehaving robot cannot
// flood the log.
bool ShouldLog(std::atomic<uint64_t>& count) {
    const uint64_t n = ++count;
    return (n & (n - 1)) == 0;
}

// ROS 2's sensor-data QoS on the reader side: best effort matches best-effort and reliable
// writers alike; volatile matches any durability.
eprosima::fastdds::dds::DataReaderQos SensorReaderQos(int depth) {
    auto qos = dds::ReliableReaderQos(depth);
    qos.reliability().kind = eprosima::fastdds::dds::BEST_EFFORT_RELIABILITY_QOS;
    return qos;
}

TimestampNs StampOf(const std_msgs::msg::Header& header) {
    return msgconv::TimeFromMsg(header.stamp());
}

}  // namespace

struct Ros2Input::Robot {
    using Pairer = StampPairer<sm::PointCloud2, Eigen::Isometry3d, sm::Image>;

    const Ros2Config& config;
    const std::string ns, id, owner;
    const Ros2Sinks& sinks;
    std::mutex mutex;  // the pairer and the camera info; held while pairs are handed on
    Pairer pairer;
    std::optional<sm::CameraInfo> camera_info;  // the newest valid one
    std::atomic<uint64_t> log_cloud{0}, log_pose{0}, log_image{0}, log_info{0}, log_unpaired{0},
        log_no_info{0};

    std::unique_ptr<dds::Reader<sm::PointCloud2PubSubType>> cloud_reader;
    std::unique_ptr<dds::Reader<nav_msgs::msg::OdometryPubSubType>> odometry_reader;
    std::unique_ptr<dds::Reader<geometry_msgs::msg::PoseStampedPubSubType>> pose_reader;
    std::unique_ptr<dds::Reader<sm::ImagePubSubType>> image_reader;
    std::unique_ptr<dds::Reader<sm::CameraInfoPubSubType>> info_reader;

    Robot(const Ros2Config& c, std::string ros_namespace, const Ros2Sinks& s)
        : config(c),
          ns(std::move(ros_namespace)),
          id(RobotIdOf(ns)),
          owner(Ros2Input::OwnerOf(ns)),
          sinks(s),
          pairer(PairerLimits{static_cast<TimestampNs>(c.sync_tolerance_s * 1e9)}) {}

    void Refuse(std::atomic<uint64_t>& count, const char* what, const std::string& why) {
        if (ShouldLog(count))
            spdlog::warn("ros2: {} of {} dropped: {} ({} so far)", what, ns, why, count.load());
    }

    void Handle(Pairer::Output&& out) {
        for (const auto& d : out.dropped) {
            Refuse(log_unpaired, d.what,
                   d.why + " (stamp " + std::to_string(d.stamp) + " ns, ros2.sync_tolerance_s " +
                       std::to_string(config.sync_tolerance_s) + ")");
        }
        for (auto& p : out.paired) HandOn(p);
    }

    // One pair becomes the camera frame (first) and the scan of the server's ingest path.
    void HandOn(Pairer::Paired& p) {
        if (p.image && !camera_info) {
            Refuse(log_no_info, "image", "no valid camera_info has arrived yet");
        } else if (p.image) {
            coral::msg::CameraFrame frame;
            frame.robot_id(id);
            frame.header(p.image->header());
            frame.image(std::move(*p.image));
            frame.camera_info(*camera_info);
            frame.T_lidar_camera(msgconv::PoseToMsg(config.T_lidar_camera));
            sinks.camera(std::move(frame), owner);
        }
        coral::msg::ScanWithPose scan;
        scan.robot_id(id);
        scan.header(p.cloud.header());
        scan.cloud(std::move(p.cloud));
        // The pose topic gives the base's pose in the odometry frame; the map wants the LiDAR's.
        scan.T_world_lidar(msgconv::PoseToMsg(p.pose * config.T_base_lidar));
        scan.has_covariance(false);
        sinks.scan(std::move(scan), owner);
    }

    void OnCloud(sm::PointCloud2&& m) {
        const TimestampNs stamp = StampOf(m.header());
        if (stamp <= 0) return Refuse(log_cloud, "cloud", "header.stamp is not positive");
        if (Status s = msgconv::CheckCloudMsg(m); !s.ok())
            return Refuse(log_cloud, "cloud", s.message());
        std::lock_guard<std::mutex> lock(mutex);
        Handle(pairer.AddCloud(stamp, std::move(m)));
    }

    void OnPose(const std_msgs::msg::Header& header, const geometry_msgs::msg::Pose& pose) {
        const TimestampNs stamp = StampOf(header);
        if (stamp <= 0) return Refuse(log_pose, "pose", "header.stamp is not positive");
        auto T_odom_base = msgconv::PoseFromMsg(pose);  // refuses non-unit quaternions
        if (!T_odom_base.ok()) return Refuse(log_pose, "pose", T_odom_base.status().message());
        std::lock_guard<std::mutex> lock(mutex);
        Handle(pairer.AddPose(stamp, *T_odom_base));
    }

    void OnImage(sm::Image&& m) {
        const TimestampNs stamp = StampOf(m.header());
        if (stamp <= 0) return Refuse(log_image, "image", "header.stamp is not positive");
        if (Status s = msgconv::CheckImageMsg(m); !s.ok())
            return Refuse(log_image, "image", s.message());
        std::lock_guard<std::mutex> lock(mutex);
        Handle(pairer.AddImage(stamp, std::move(m)));
    }

    void OnCameraInfo(sm::CameraInfo&& m) {
        if (auto k = msgconv::IntrinsicsFromMsg(m); !k.ok())
            return Refuse(log_info, "camera_info", k.status().message());
        std::lock_guard<std::mutex> lock(mutex);
        camera_info = std::move(m);
    }

    void CreateReaders(dds::Participant& participant) {
        using dds::SampleInfo;
        cloud_reader = participant.CreateReader<sm::PointCloud2PubSubType>(
            DdsTopicOf(ns, config.cloud_topic), SensorReaderQos(5),
            [this](sm::PointCloud2&& m, const SampleInfo&) { OnCloud(std::move(m)); });
        if (config.pose_type == PoseType::kOdometry) {
            odometry_reader = participant.CreateReader<nav_msgs::msg::OdometryPubSubType>(
                DdsTopicOf(ns, config.pose_topic), SensorReaderQos(50),
                [this](nav_msgs::msg::Odometry&& m, const SampleInfo&) {
                    OnPose(m.header(), m.pose().pose());
                });
        } else {
            pose_reader = participant.CreateReader<geometry_msgs::msg::PoseStampedPubSubType>(
                DdsTopicOf(ns, config.pose_topic), SensorReaderQos(50),
                [this](geometry_msgs::msg::PoseStamped&& m, const SampleInfo&) {
                    OnPose(m.header(), m.pose());
                });
        }
        image_reader = participant.CreateReader<sm::ImagePubSubType>(
            DdsTopicOf(ns, config.image_topic), SensorReaderQos(5),
            [this](sm::Image&& m, const SampleInfo&) { OnImage(std::move(m)); });
        info_reader = participant.CreateReader<sm::CameraInfoPubSubType>(
            DdsTopicOf(ns, config.camera_info_topic), SensorReaderQos(5),
            [this](sm::CameraInfo&& m, const SampleInfo&) { OnCameraInfo(std::move(m)); });
    }

    // Readers go first, so no callback runs on a half-destroyed robot.
    ~Robot() {
        info_reader.reset();
        image_reader.reset();
        pose_reader.reset();
        odometry_reader.reset();
        cloud_reader.reset();
    }
};

Ros2Input::Ros2Input(const Ros2Config& config, dds::Participant& participant, Ros2Sinks sinks)
    : sinks_(std::move(sinks)) {
    for (const auto& ns : config.robots) {
        robots_.push_back(std::make_unique<Robot>(config, ns, sinks_));
        robots_.back()->CreateReaders(participant);
        spdlog::info("ros2: robot '{}' from {} ({}, {} as {}, {}, {})", robots_.back()->id, ns,
                     DdsTopicOf(ns, config.cloud_topic), DdsTopicOf(ns, config.pose_topic),
                     config.pose_type == PoseType::kOdometry ? "Odometry" : "PoseStamped",
                     DdsTopicOf(ns, config.image_topic), DdsTopicOf(ns, config.camera_info_topic));
    }
}

Ros2Input::~Ros2Input() { robots_.clear(); }

}  // namespace coral::server::ros2
