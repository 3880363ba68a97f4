#pragma once
// The ROS 2-typed results of coral-server (docs/ros2.md), per configured namespace:
//   rt/<ns>/coral/match_pose  geometry_msgs/PoseStamped: the best match's pose in the map frame
//   rt/<ns>/coral/reply       coral::msg::RecognizeReply: the whole answer (every match, status)
// Reliable, volatile writers, so ROS 2 subscribers of either reliability match.
#include <map>
#include <memory>
#include <string>

#include "coralPubSubTypes.h"
#include "idl/dds/Participant.hpp"
#include "ros2PubSubTypes.h"
#include "server/Jobs.hpp"
#include "server/ros2/Ros2Config.hpp"

namespace coral::server::ros2 {

class Ros2Output {
  public:
    // Throws std::runtime_error when a writer cannot be created (start-up path).
    Ros2Output(const Ros2Config& config, dds::Participant& participant);
    ~Ros2Output();

    // The reply of a query for `robot_id`, and (when it was answered with a match) the best
    // match's pose stamped with `stamp` (the cloud the query waited for). False when nothing
    // could be written.
    bool Publish(const std::string& robot_id, TimestampNs stamp, const RecognizeOutcome& outcome,
                 const coral::msg::RecognizeReply& reply);

  private:
    struct Writers {
        std::unique_ptr<dds::Writer<geometry_msgs::msg::PoseStampedPubSubType>> pose;
        std::unique_ptr<dds::Writer<coral::msg::RecognizeReplyPubSubType>> reply;
    };
    const Ros2Config config_;
    std::map<std::string, Writers> robots_;  // by robot id
};

// The DDS topics of a namespace's results ("rt/robot1/coral/match_pose", ".../reply").
std::string MatchPoseTopicOf(const std::string& ros_namespace);
std::string ReplyTopicOf(const std::string& ros_namespace);

}  // namespace coral::server::ros2
