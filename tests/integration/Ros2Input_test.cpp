// ROS 2 input mode (docs/ros2.md) against a real coral-server process on loopback (DDS domain
// 72): a robot written with plain Fast DDS and only ROS 2 names and layouts (rt/<ns>/points as
// sensor_msgs::msg::dds_::PointCloud2_, odom as nav_msgs Odometry or a geometry_msgs
// PoseStamped topic, image, camera_info; no coral type among its inputs) streams a simulated run;
// the server, holding a map of that run, pairs the topics by stamp, recognises the robot's place
// every query_period_s and publishes a geometry_msgs PoseStamped of the best match on
// rt/<ns>/coral/match_pose. The odometry is of the robot's base, 1.2 m below and 0.5 m behind a
// yawed LiDAR (ros2.T_base_lidar), so the frame convention is checked too. Malformed clouds, a
// non-unit quaternion, an unpaired cloud and an unconfigured namespace are sent in the middle: they
// are dropped and the server keeps serving.
#include <condition_variable>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <iomanip>
#include <mutex>
#include <sstream>

#include "coralPubSubTypes.h"
#include "idl/dds/DdsConfig.hpp"
#include "ros2PubSubTypes.h"
#include "tests/integration/ServiceFixture.hpp"

namespace coral::testing {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace sm = sensor_msgs::msg;
namespace gm = geometry_msgs::msg;

constexpr int kDomain = 72;

builtin_interfaces::msg::Time RosTime(TimestampNs t) {
    builtin_interfaces::msg::Time out;
    out.sec(static_cast<int32_t>(t / 1000000000LL));
    out.nanosec(static_cast<uint32_t>(t % 1000000000LL));
    return out;
}

TimestampNs FromRosTime(const builtin_interfaces::msg::Time& t) {
    return static_cast<TimestampNs>(t.sec()) * 1000000000LL + t.nanosec();
}

gm::Pose RosPose(const Eigen::Isometry3d& T) {
    gm::Pose p;
    p.position().x(T.translation().x());
    p.position().y(T.translation().y());
    p.position().z(T.translation().z());
    const Eigen::Quaterniond q(T.rotation());
    p.orientation().x(q.x());
    p.orientation().y(q.y());
    p.orientation().z(q.z());
    p.orientation().w(q.w());
    return p;
}

Eigen::Vector3d PositionOf(const gm::Pose& p) {
    return {p.position().x(), p.position().y(), p.position().z()};
}

// A cloud as a ROS 2 LiDAR driver writes it: x y z intensity FLOAT32, 16 bytes a point.
sm::PointCloud2 RosCloud(const LidarCloud& cloud, TimestampNs stamp) {
    sm::PointCloud2 m;
    m.header().stamp(RosTime(stamp));
    m.header().frame_id("lidar");
    std::vector<sm::PointField> fields;
    const char* names[] = {"x", "y", "z", "intensity"};
    for (uint32_t i = 0; i < 4; ++i) {
        sm::PointField f;
        f.name(names[i]);
        f.offset(4 * i);
        f.datatype(7);  // FLOAT32
        f.count(1);
        fields.push_back(f);
    }
    m.fields(fields);
    m.height(1);
    m.width(static_cast<uint32_t>(cloud.size()));
    m.point_step(16);
    m.row_step(16 * m.width());
    std::vector<uint8_t> data(cloud.size() * 16);
    for (size_t i = 0; i < cloud.size(); ++i) {
        const float v[4] = {cloud[i].x, cloud[i].y, cloud[i].z, cloud[i].intensity};
        std::memcpy(&data[16 * i], v, sizeof v);
    }
    m.data(std::move(data));
    m.is_dense(true);
    return m;
}

sm::Image RosImage(const cv::Mat& bgr, TimestampNs stamp) {
    sm::Image m;
    m.header().stamp(RosTime(stamp));
    m.header().frame_id("camera");
    m.height(static_cast<uint32_t>(bgr.rows));
    m.width(static_cast<uint32_t>(bgr.cols));
    m.encoding("bgr8");
    m.step(static_cast<uint32_t>(bgr.cols * 3));
    std::vector<uint8_t> data(static_cast<size_t>(bgr.rows) * bgr.cols * 3);
    for (int r = 0; r < bgr.rows; ++r)
        std::memcpy(&data[static_cast<size_t>(r) * bgr.cols * 3], bgr.ptr(r), bgr.cols * 3);
    m.data(std::move(data));
    return m;
}

sm::CameraInfo RosCameraInfo(const CameraIntrinsics& k, TimestampNs stamp) {
    sm::CameraInfo m;
    m.header().stamp(RosTime(stamp));
    m.header().frame_id("camera");
    m.width(static_cast<uint32_t>(k.width));
    m.height(static_cast<uint32_t>(k.height));
    m.distortion_model("plumb_bob");
    m.d(std::vector<double>(5, 0.0));
    std::array<double, 9> K{}, R{};
    std::array<double, 12> P{};
    for (int i = 0; i < 9; ++i) K[i] = k.K(i / 3, i % 3);
    R[0] = R[4] = R[8] = 1;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) P[r * 4 + c] = k.K(r, c);
    m.k(K);
    m.r(R);
    m.p(P);
    return m;
}

// A ROS 2 robot as rmw_fastrtps puts it on the wire: one participant, rt/ topics, ROS 2 type
// names, sensor-data QoS (best effort) for the cloud and image, ROS's default (reliable) for
// the rest. Results are read the same way.
class Ros2Robot {
  public:
    template <typename Msg>
    struct Inbox : fdds::DataReaderListener {
        std::mutex mutex;
        std::condition_variable cv;
        std::vector<Msg> got;
        void on_data_available(fdds::DataReader* reader) override {
            Msg m;
            fdds::SampleInfo info;
            while (reader->take_next_sample(&m, &info) ==
                   eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
                if (!info.valid_data) continue;
                std::lock_guard<std::mutex> lock(mutex);
                got.push_back(m);
                cv.notify_all();
            }
        }
        template <typename Pred>
        bool WaitFor(std::chrono::seconds timeout, Pred pred) {
            std::unique_lock<std::mutex> lock(mutex);
            return cv.wait_for(lock, timeout, [&] { return pred(got); });
        }
    };

    // The pose as nav_msgs/Odometry (of base_link in odom) or as geometry_msgs/PoseStamped.
    Ros2Robot(int domain, const std::string& ns, bool odometry = true,
              const std::string& pose_topic = "odom")
        : odometry_(odometry) {
        dds::TransportConfig loopback;  // as a profile on a robot whose peers are on loopback
        loopback.udp_interfaces = {"127.0.0.1"};
        participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
            domain, dds::MakeParticipantQos("ros2_robot", loopback));
        publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
        subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
        cloud = Writer<sm::PointCloud2PubSubType>("rt" + ns + "/points", SensorData());
        if (odometry)
            odom =
                Writer<nav_msgs::msg::OdometryPubSubType>("rt" + ns + "/" + pose_topic, Default());
        else
            odom = Writer<gm::PoseStampedPubSubType>("rt" + ns + "/" + pose_topic, Default());
        image = Writer<sm::ImagePubSubType>("rt" + ns + "/image", SensorData());
        info = Writer<sm::CameraInfoPubSubType>("rt" + ns + "/camera_info", Default());
        Reader<gm::PoseStampedPubSubType>("rt" + ns + "/coral/match_pose", &poses);
        Reader<coral::msg::RecognizeReplyPubSubType>("rt" + ns + "/coral/reply", &replies);
    }
    ~Ros2Robot() {
        participant_->delete_contained_entities();
        fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    }

    // Every writer and reader matched with the server's (discovery done).
    bool WaitMatched(std::chrono::seconds timeout) {
        const auto until = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < until) {
            bool all = true;
            for (auto* w : {cloud, odom, image, info}) {
                fdds::PublicationMatchedStatus s;
                w->get_publication_matched_status(s);
                all = all && s.current_count > 0;
            }
            for (auto* r : readers_) {
                fdds::SubscriptionMatchedStatus s;
                r->get_subscription_matched_status(s);
                all = all && s.current_count > 0;
            }
            if (all) return true;
            std::this_thread::sleep_for(20ms);
        }
        return false;
    }

    template <typename PubSub>
    fdds::DataWriter* Writer(const std::string& topic, const fdds::DataWriterQos& qos) {
        fdds::TypeSupport type(new PubSub());
        type.register_type(participant_);
        types_.push_back(type.get_type_name());
        auto* t = participant_->create_topic(topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
        return publisher_->create_datawriter(t, qos);
    }

    bool WritePose(TimestampNs stamp, const gm::Pose& T_odom_base) {
        if (odometry_) {
            nav_msgs::msg::Odometry m;
            m.header().stamp(RosTime(stamp));
            m.header().frame_id("odom");
            m.child_frame_id("base_link");
            m.pose().pose(T_odom_base);
            return odom->write(&m);
        }
        gm::PoseStamped m;
        m.header().stamp(RosTime(stamp));
        m.header().frame_id("odom");
        m.pose(T_odom_base);
        return odom->write(&m);
    }

    fdds::DataWriter *cloud = nullptr, *odom = nullptr, *image = nullptr, *info = nullptr;
    Inbox<gm::PoseStamped> poses;
    Inbox<coral::msg::RecognizeReply> replies;
    std::vector<std::string> types_;

  private:
    static fdds::DataWriterQos SensorData() {
        fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
        q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
        q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
        q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
        q.history().depth = 5;
        q.endpoint().history_memory_policy =
            eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
        return q;
    }
    static fdds::DataWriterQos Default() {
        fdds::DataWriterQos q = SensorData();
        q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
        q.history().depth = 10;
        return q;
    }
    template <typename PubSub, typename Listener>
    void Reader(const std::string& topic, Listener* listener) {
        fdds::TypeSupport type(new PubSub());
        type.register_type(participant_);
        auto* t = participant_->create_topic(topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
        fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
        q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
        q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
        q.history().depth = 100;
        q.endpoint().history_memory_policy =
            eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
        readers_.push_back(subscriber_->create_datareader(t, q, listener));
    }

    const bool odometry_;
    fdds::DomainParticipant* participant_ = nullptr;
    fdds::Publisher* publisher_ = nullptr;
    fdds::Subscriber* subscriber_ = nullptr;
    std::vector<fdds::DataReader*> readers_;
};

// A YAML pose {translation_m, rotation_xyzw} at full precision.
std::string YamlPose(const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.rotation());
    std::ostringstream out;
    out << std::setprecision(17) << "{translation_m: [" << T.translation().x() << ", "
        << T.translation().y() << ", " << T.translation().z() << "], rotation_xyzw: [" << q.x()
        << ", " << q.y() << ", " << q.z() << ", " << q.w() << "]}";
    return out.str();
}

// The pose topic's type and name: the two pose_type values.
struct PoseVariant {
    bool odometry;
    const char* topic;
    const char* type_name;
};

void PrintTo(const PoseVariant& v, std::ostream* os) { *os << v.type_name; }

class Ros2Input : public ::testing::TestWithParam<PoseVariant> {};

TEST_P(Ros2Input, PlainRos2RobotGetsTheRightMatchPose) {
    const PoseVariant& variant = GetParam();
    auto data = ServiceData::Make("ros2");
    ASSERT_TRUE(data) << "fixture failed";
    const RunInfo& run = data->RunAt(0);  // the map's run (map_a)
    auto first = data->data->Load(run.name, 0, kFrameAll);
    ASSERT_TRUE(first.ok()) << first.status().ToString();

    // Namespaces unique to this process: ROS 2 topics carry no coral prefix.
    const std::string ns = "/" + TestPrefix();
    Eigen::Isometry3d T_base_lidar = Eigen::Isometry3d::Identity();
    T_base_lidar.translate(Eigen::Vector3d(0.5, 0.0, 1.2));
    T_base_lidar.rotate(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
    const std::string extra =
        "ros2:\n  enabled: true\n  robots: [" + ns + ", " + ns +
        "_idle]\n  pose_type: " + (variant.odometry ? "odometry" : "pose_stamped") +
        "\n  topics: {pose: " + variant.topic +
        "}\n  sync_tolerance_s: 0.02\n  query_period_s: 0.2\n  k: 3\n  T_lidar_camera: " +
        YamlPose(first->T_lidar_camera) + "\n  T_base_lidar: " + YamlPose(T_base_lidar) + "\n";
    ServerProcess server(data->WriteConfig(kDomain, extra), data->dir / "server.log");

    Ros2Robot robot(kDomain, ns, variant.odometry, variant.topic);
    EXPECT_EQ(robot.types_.at(0), "sensor_msgs::msg::dds_::PointCloud2_");
    EXPECT_EQ(robot.types_.at(1), variant.type_name);
    EXPECT_EQ(robot.types_.at(2), "sensor_msgs::msg::dds_::Image_");
    EXPECT_EQ(robot.types_.at(3), "sensor_msgs::msg::dds_::CameraInfo_");
    ASSERT_TRUE(robot.WaitMatched(60s))
        << "the server's ROS 2 endpoints did not match; see " << (data->dir / "server.log");
    Ros2Robot stranger(kDomain, ns + "_unknown");  // a namespace the server was not given

    std::map<TimestampNs, Eigen::Isometry3d> T_world_base;  // ground truth by stamp
    const int last = data->frames - 1;
    for (int i = 0; i <= last; ++i) {
        auto f = data->data->Load(run.name, i, kFrameAll);
        ASSERT_TRUE(f.ok()) << f.status().ToString();
        const TimestampNs stamp = SentStamp(*f);
        T_world_base[stamp] = f->T_world_lidar * T_base_lidar.inverse();
        sm::CameraInfo info = RosCameraInfo(f->intrinsics, stamp);
        sm::Image image = RosImage(f->image, stamp);
        sm::PointCloud2 cloud = RosCloud(f->cloud, stamp);
        ASSERT_TRUE(robot.info->write(&info));
        ASSERT_TRUE(robot.image->write(&image));
        ASSERT_TRUE(robot.WritePose(stamp, RosPose(T_world_base[stamp])));
        ASSERT_TRUE(robot.cloud->write(&cloud));
        if (i == last / 2) {
            // Bad input in the middle of the run; every piece must be dropped.
            sm::PointCloud2 short_data = RosCloud(f->cloud, stamp + 1000000);
            short_data.data().resize(short_data.data().size() / 2);
            sm::PointCloud2 no_step = RosCloud(f->cloud, stamp + 2000000);
            no_step.point_step(0);
            gm::Pose skewed = RosPose(T_world_base[stamp]);
            skewed.orientation().w(2.0);  // not a unit quaternion
            // A good cloud 60 ms after the frame: no pose within 20 ms, so it must not pair.
            sm::PointCloud2 unpaired = RosCloud(f->cloud, stamp + 60000000);
            for (auto* m : {&short_data, &no_step, &unpaired}) ASSERT_TRUE(robot.cloud->write(m));
            ASSERT_TRUE(robot.WritePose(stamp + 3000000, skewed));
            ASSERT_TRUE(stranger.cloud->write(&cloud));
        }
        std::this_thread::sleep_for(100ms);
    }

    // The query after the last frame describes exactly the map's last place.
    const TimestampNs last_stamp = T_world_base.rbegin()->first;
    const bool arrived = robot.poses.WaitFor(30s, [&](const std::vector<gm::PoseStamped>& got) {
        return !got.empty() && FromRosTime(got.back().header().stamp()) == last_stamp;
    });
    ASSERT_TRUE(arrived) << "no match pose for the last frame; see " << (data->dir / "server.log");
    EXPECT_TRUE(server.Running());

    std::vector<gm::PoseStamped> poses;  // a copy: the listener must not wait on our lock
    {
        std::lock_guard<std::mutex> lock(robot.poses.mutex);
        poses = robot.poses.got;
    }
    EXPECT_GE(poses.size(), 3u);
    double largest_error_m = 0;
    for (const auto& p : poses) {
        EXPECT_EQ(p.header().frame_id(), "map");
        const TimestampNs stamp = FromRosTime(p.header().stamp());
        ASSERT_TRUE(T_world_base.count(stamp))
            << "a match pose stamped " << stamp << " ns, which is no frame the robot sent";
        // Queries run while frames stream in, so one may describe a few frames later than the
        // one it waited for (frames are 2 m apart, the run 30 m long).
        const double error_m = (PositionOf(p.pose()) - T_world_base[stamp].translation()).norm();
        EXPECT_LT(error_m, 8.5) << "match pose at " << stamp;
        largest_error_m = std::max(largest_error_m, error_m);
    }
    std::printf("%zu match poses, largest position error %.2f m\n", poses.size(), largest_error_m);
    const gm::PoseStamped& final_pose = poses.back();
    const Eigen::Isometry3d& truth = T_world_base[last_stamp];
    EXPECT_LT((PositionOf(final_pose.pose()) - truth.translation()).norm(), 0.05);
    const Eigen::Quaterniond q(
        final_pose.pose().orientation().w(), final_pose.pose().orientation().x(),
        final_pose.pose().orientation().y(), final_pose.pose().orientation().z());
    EXPECT_LT(q.angularDistance(Eigen::Quaterniond(truth.rotation())), 1e-3);

    // The coral reply of the same query, on rt/<ns>/coral/reply: OK, best match the last frame.
    ASSERT_TRUE(robot.replies.WaitFor(5s,
                                      [&](const std::vector<coral::msg::RecognizeReply>& got) {
                                          return !got.empty() &&
                                                 got.back().status() == coral::msg::STATUS_OK &&
                                                 !got.back().matches().empty() &&
                                                 got.back().matches()[0].source_frame() ==
                                                     static_cast<uint32_t>(last);
                                      }))
        << "see " << (data->dir / "server.log");
    coral::msg::RecognizeReply reply;
    {
        std::lock_guard<std::mutex> lock(robot.replies.mutex);
        reply = robot.replies.got.back();
    }
    EXPECT_EQ(reply.robot_id(), TestPrefix());
    EXPECT_EQ(reply.client_id(), "coral-server/ros2");
    EXPECT_LE(reply.matches().size(), 3u);
    EXPECT_EQ(server.Kill(SIGINT), 0) << server.Tail();
}

INSTANTIATE_TEST_SUITE_P(PoseTypes, Ros2Input,
                         ::testing::Values(PoseVariant{true, "odom",
                                                       "nav_msgs::msg::dds_::Odometry_"},
                                           PoseVariant{false, "ground_truth/pose",
                                                       "geometry_msgs::msg::dds_::PoseStamped_"}),
                         [](const ::testing::TestParamInfo<PoseVariant>& info) {
                             return std::string(info.param.odometry ? "Odometry" : "PoseStamped");
                         });

}  // namespace
}  // namespace coral::testing
