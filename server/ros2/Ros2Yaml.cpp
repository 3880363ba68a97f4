// The one place where the `ros2:` section of the server YAML is read.
#include "server/ros2/Ros2Yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>

namespace coral::server::ros2 {

namespace {

struct KeyError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

void CheckKeys(const YAML::Node& node, const std::string& where,
               const std::set<std::string>& known) {
    if (!node.IsMap()) throw KeyError(where + " must be a mapping");
    for (const auto& kv : node) {
        const std::string key = kv.first.as<std::string>();
        if (!known.count(key)) throw KeyError("unknown key '" + where + "." + key + "'");
    }
}

template <typename T>
void Read(const YAML::Node& node, const char* key, const std::string& where, T& out) {
    if (!node[key]) return;
    try {
        out = node[key].as<T>();
    } catch (const YAML::Exception&) {
        throw KeyError("key '" + where + "." + key + "' has the wrong type");
    }
}

// {translation_m: [x, y, z], rotation_xyzw: [x, y, z, w]} (ROS's quaternion order).
void ReadPose(const YAML::Node& node, const char* key, Eigen::Isometry3d& out) {
    if (!node[key]) return;
    const std::string where = std::string("ros2.") + key;
    const YAML::Node n = node[key];
    CheckKeys(n, where, {"translation_m", "rotation_xyzw"});
    std::vector<double> t{0, 0, 0}, q{0, 0, 0, 1};
    Read(n, "translation_m", where, t);
    Read(n, "rotation_xyzw", where, q);
    if (t.size() != 3) throw KeyError(where + ".translation_m must hold 3 numbers [m]");
    if (q.size() != 4) throw KeyError(where + ".rotation_xyzw must hold 4 numbers (x y z w)");
    for (double v : t)
        if (!std::isfinite(v)) throw KeyError(where + ".translation_m must be finite");
    const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
    const double norm = quat.norm();
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-3) {
        throw KeyError(where + ".rotation_xyzw must be a unit quaternion (norm " +
                       std::to_string(norm) + ")");
    }
    out = Eigen::Isometry3d::Identity();
    out.linear() = quat.normalized().toRotationMatrix();
    out.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
}

}  // namespace

Result<Ros2Config> Ros2ConfigFromYaml(const YAML::Node& node) {
    Ros2Config c;
    try {
        if (!node || node.IsNull()) return c;
        CheckKeys(node, "ros2",
                  {"enabled", "robots", "topics", "pose_type", "sync_tolerance_s", "query_period_s",
                   "k", "T_lidar_camera", "T_base_lidar", "map_frame"});
        Read(node, "enabled", "ros2", c.enabled);
        Read(node, "robots", "ros2", c.robots);
        if (const YAML::Node t = node["topics"]) {
            CheckKeys(t, "ros2.topics", {"cloud", "pose", "image", "camera_info"});
            Read(t, "cloud", "ros2.topics", c.cloud_topic);
            Read(t, "pose", "ros2.topics", c.pose_topic);
            Read(t, "image", "ros2.topics", c.image_topic);
            Read(t, "camera_info", "ros2.topics", c.camera_info_topic);
        }
        std::string pose_type;
        Read(node, "pose_type", "ros2", pose_type);
        if (pose_type == "odometry") {
            c.pose_type = PoseType::kOdometry;
        } else if (pose_type == "pose_stamped") {
            c.pose_type = PoseType::kPoseStamped;
        } else if (!pose_type.empty()) {
            throw KeyError("ros2.pose_type must be odometry or pose_stamped, not '" +
                           pose_type.substr(0, 64) + "'");
        }
        Read(node, "sync_tolerance_s", "ros2", c.sync_tolerance_s);
        Read(node, "query_period_s", "ros2", c.query_period_s);
        Read(node, "k", "ros2", c.k);
        ReadPose(node, "T_lidar_camera", c.T_lidar_camera);
        ReadPose(node, "T_base_lidar", c.T_base_lidar);
        Read(node, "map_frame", "ros2", c.map_frame);
    } catch (const KeyError& e) {
        return Status::BadInput(e.what());
    } catch (const YAML::Exception& e) {
        return Status::BadInput(std::string("ros2: ") + e.what());
    }
    if (Status s = ValidateRos2Config(c); !s.ok()) return s;
    return c;
}

}  // namespace coral::server::ros2
