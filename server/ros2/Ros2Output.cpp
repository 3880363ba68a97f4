#include "server/ros2/Ros2Output.hpp"

#include "idl/convert/MsgConvert.hpp"

namespace coral::server::ros2 {

std::string MatchPoseTopicOf(const std::string& ros_namespace) {
    return DdsTopicOf(ros_namespace, "coral/match_pose");
}

std::string ReplyTopicOf(const std::string& ros_namespace) {
    return DdsTopicOf(ros_namespace, "coral/reply");
}

Ros2Output::Ros2Output(const Ros2Config& config, dds::Participant& participant) : config_(config) {
    for (const auto& ns : config.robots) {
        Writers& w = robots_[RobotIdOf(ns)];
        w.pose = participant.CreateWriter<geometry_msgs::msg::PoseStampedPubSubType>(
            MatchPoseTopicOf(ns), dds::ReliableWriterQos(8));
        w.reply = participant.CreateWriter<coral::msg::RecognizeReplyPubSubType>(
            ReplyTopicOf(ns), dds::ReliableWriterQos(8));
    }
}

Ros2Output::~Ros2Output() {
    const eprosima::fastrtps::Duration_t ack_wait(0, 500000000);
    for (auto& [id, w] : robots_) w.reply->raw()->wait_for_acknowledgments(ack_wait);
}

bool Ros2Output::Publish(const std::string& robot_id, TimestampNs stamp,
                         const RecognizeOutcome& outcome, const coral::msg::RecognizeReply& reply) {
    auto it = robots_.find(robot_id);
    if (it == robots_.end()) return false;
    bool ok = it->second.reply->Write(reply);
    if (outcome.status.ok() && !outcome.matches.empty()) {
        // The place's stored pose is its LiDAR's; published as the pose topic's frame (base).
        const Eigen::Isometry3d T_map_base =
            outcome.matches.front().T_world_place * config_.T_base_lidar.inverse();
        geometry_msgs::msg::PoseStamped pose;
        pose.header().stamp(msgconv::TimeToMsg(stamp));
        pose.header().frame_id(config_.map_frame);
        pose.pose(msgconv::PoseToMsg(T_map_base));
        ok = it->second.pose->Write(pose) && ok;
    }
    return ok;
}

}  // namespace coral::server::ros2
