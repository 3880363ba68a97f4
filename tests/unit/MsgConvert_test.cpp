// Round trips and every rejection case of the message conversions (idl/convert) and the PCL
// packing (client/Pack).
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "client/Pack.hpp"
#include "idl/convert/MsgConvert.hpp"

namespace coral {
namespace {

using msgconv::CloudFromMsg;
using msgconv::CloudToMsg;

cv::Mat MakeImage(int type, int rows, int cols) {
    cv::Mat m(rows, cols, type);
    cv::randu(m, 0, type == CV_16UC1 ? 65535 : 255);
    return m;
}

struct EncodingCase {
    const char* encoding;
    int type;
};
void PrintTo(const EncodingCase& c, std::ostream* os) { *os << c.encoding; }

class ImageRoundTrip : public ::testing::TestWithParam<EncodingCase> {};

TEST_P(ImageRoundTrip, PixelsSurvive) {
    const auto& p = GetParam();
    cv::Mat image = MakeImage(p.type, 7, 13);
    sensor_msgs::msg::Image msg;
    ASSERT_TRUE(msgconv::ImageToMsg(image, p.encoding, msg).ok());
    EXPECT_EQ(msg.encoding(), p.encoding);
    EXPECT_EQ(msg.step(), 13u * image.elemSize());
    auto back = msgconv::ImageFromMsg(msg);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->type(), p.type);
    EXPECT_EQ(cv::norm(image, *back, cv::NORM_INF), 0.0);
}

INSTANTIATE_TEST_SUITE_P(
    Encodings, ImageRoundTrip,
    ::testing::Values(EncodingCase{"mono8", CV_8UC1}, EncodingCase{"mono16", CV_16UC1},
                      EncodingCase{"rgb8", CV_8UC3}, EncodingCase{"bgr8", CV_8UC3},
                      EncodingCase{"rgba8", CV_8UC4}, EncodingCase{"bgra8", CV_8UC4}));

TEST(ImageConvert, EncodingDerivedFromMatType) {
    sensor_msgs::msg::Image msg;
    ASSERT_TRUE(msgconv::ImageToMsg(MakeImage(CV_8UC3, 2, 2), "", msg).ok());
    EXPECT_EQ(msg.encoding(), "bgr8");
    ASSERT_TRUE(msgconv::ImageToMsg(MakeImage(CV_16UC1, 2, 2), "", msg).ok());
    EXPECT_EQ(msg.encoding(), "mono16");
    EXPECT_FALSE(msgconv::ImageToMsg(cv::Mat(2, 2, CV_32FC1), "", msg).ok());
    EXPECT_FALSE(msgconv::ImageToMsg(MakeImage(CV_8UC1, 2, 2), "rgb8", msg).ok());
}

TEST(ImageConvert, RowPaddingInStepIsSkipped) {
    cv::Mat image = MakeImage(CV_8UC3, 4, 5);
    sensor_msgs::msg::Image msg;
    msg.height(4);
    msg.width(5);
    msg.encoding("bgr8");
    msg.step(5 * 3 + 9);  // 9 bytes of padding per row
    msg.data().assign(4 * msg.step(), 0xAB);
    for (int r = 0; r < 4; ++r) std::memcpy(msg.data().data() + r * msg.step(), image.ptr(r), 15);
    auto back = msgconv::ImageFromMsg(msg);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(cv::norm(image, *back, cv::NORM_INF), 0.0);
}

TEST(ImageConvert, BigEndianMono16IsSwapped) {
    sensor_msgs::msg::Image msg;
    msg.height(1);
    msg.width(1);
    msg.encoding("mono16");
    msg.step(2);
    msg.is_bigendian(1);
    msg.data() = {0x12, 0x34};
    auto back = msgconv::ImageFromMsg(msg);
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back->at<uint16_t>(0, 0), 0x1234);
}

sensor_msgs::msg::Image ValidImageMsg() {
    sensor_msgs::msg::Image msg;
    msgconv::ImageToMsg(MakeImage(CV_8UC3, 4, 6), "rgb8", msg);
    return msg;
}

void ExpectBadInput(const Status& s, const std::string& needle) {
    EXPECT_EQ(s.code(), StatusCode::kBadInput) << s.ToString();
    EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
}

TEST(ImageConvert, RejectsShortData) {
    auto msg = ValidImageMsg();
    msg.data().resize(msg.data().size() - 1);
    ExpectBadInput(msgconv::ImageFromMsg(msg).status(), "height*step");
}

TEST(ImageConvert, RejectsUnknownEncoding) {
    auto msg = ValidImageMsg();
    msg.encoding("yuv422");
    ExpectBadInput(msgconv::ImageFromMsg(msg).status(), "yuv422");
}

TEST(ImageConvert, RejectsZeroSize) {
    auto msg = ValidImageMsg();
    msg.width(0);
    ExpectBadInput(msgconv::ImageFromMsg(msg).status(), "zero size");
    EXPECT_FALSE(msgconv::ImageToMsg(cv::Mat(), "mono8", msg).ok());
}

TEST(ImageConvert, RejectsStepShorterThanRow) {
    auto msg = ValidImageMsg();
    msg.step(msg.width() * 3 - 1);
    ExpectBadInput(msgconv::ImageFromMsg(msg).status(), "step");
}

// Issue 12 item 1: a 1x1 mono16 frame with step 3 made cv::Mat throw ("Step must be a multiple
// of esz1") on the server's ingest thread, which ended the process.
TEST(ImageConvert, RejectsStepThatSplitsAChannelValue) {
    sensor_msgs::msg::Image msg;
    msg.encoding("mono16");
    msg.width(1);
    msg.height(1);
    msg.step(3);
    msg.data().assign(3, 0);
    ExpectBadInput(msgconv::CheckImageMsg(msg), "not a multiple");
    ExpectBadInput(msgconv::ImageFromMsg(msg).status(), "image.step 3");
    msg.step(4);
    msg.data().assign(4, 0);
    EXPECT_TRUE(msgconv::ImageFromMsg(msg).ok());  // padding in whole channel values is fine
    msg.encoding("rgb8");                          // 1-byte channels: any step >= the row
    msg.step(5);
    msg.data().assign(5, 0);
    EXPECT_TRUE(msgconv::ImageFromMsg(msg).ok());
}

TEST(ImageConvert, RejectsHugeSides) {
    auto msg = ValidImageMsg();
    msg.width(msgconv::kMaxImageSide + 1);
    ExpectBadInput(msgconv::CheckImageMsg(msg), "larger than");
}

LidarCloud MakeCloud(int n) {
    LidarCloud cloud;
    for (int i = 0; i < n; ++i) cloud.push_back({0.5f * i, -0.25f * i, 0.1f * i, 0.01f * i});
    return cloud;
}

TEST(CloudConvert, CoreCloudRoundTrip) {
    const auto cloud = MakeCloud(100);
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(cloud, msg);
    auto back = CloudFromMsg(msg);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ASSERT_EQ(back->size(), cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
        EXPECT_EQ((*back)[i].x, cloud[i].x);
        EXPECT_EQ((*back)[i].intensity, cloud[i].intensity);
    }
}

TEST(CloudConvert, PclXYZIRoundTripWithPadding) {
    pcl::PointCloud<pcl::PointXYZI> cloud;
    for (int i = 0; i < 50; ++i) {
        pcl::PointXYZI p;
        p.x = i;
        p.y = -i;
        p.z = 0.5f * i;
        p.intensity = 0.02f * i;
        cloud.push_back(p);
    }
    sensor_msgs::msg::PointCloud2 msg;
    client::PackCloud(cloud, msg);
    EXPECT_EQ(msg.point_step(), sizeof(pcl::PointXYZI));
    EXPECT_GT(msg.point_step(), 16u);  // PCL's layout has padding
    auto back = client::UnpackCloudXYZI(msg);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ASSERT_EQ(back->size(), cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
        EXPECT_EQ((*back)[i].x, cloud[i].x);
        EXPECT_EQ((*back)[i].y, cloud[i].y);
        EXPECT_EQ((*back)[i].z, cloud[i].z);
        EXPECT_EQ((*back)[i].intensity, cloud[i].intensity);
    }
}

TEST(CloudConvert, PclXYZRoundTripAndMissingIntensityIsZero) {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    for (int i = 0; i < 20; ++i) cloud.push_back(pcl::PointXYZ(i, 2 * i, 3 * i));
    sensor_msgs::msg::PointCloud2 msg;
    client::PackCloud(cloud, msg);
    auto xyz = client::UnpackCloudXYZ(msg);
    ASSERT_TRUE(xyz.ok());
    ASSERT_EQ(xyz->size(), cloud.size());
    EXPECT_EQ((*xyz)[7].y, 14.f);
    auto xyzi = client::UnpackCloudXYZI(msg);
    ASSERT_TRUE(xyzi.ok());
    EXPECT_EQ((*xyzi)[7].intensity, 0.f);
}

sensor_msgs::msg::PointField Field(const char* name, uint32_t offset, uint8_t type) {
    sensor_msgs::msg::PointField f;
    f.name(name);
    f.offset(offset);
    f.datatype(type);
    f.count(1);
    return f;
}

// A cloud laid out as intensity(uint16) z(double) pad y(float) x(float): any order and type.
TEST(CloudConvert, AnyFieldOrderAndTypes) {
    sensor_msgs::msg::PointCloud2 msg;
    msg.fields({Field("intensity", 0, 4), Field("z", 2, 8), Field("y", 14, 7), Field("x", 18, 7)});
    msg.point_step(24);
    msg.height(2);
    msg.width(3);
    msg.row_step(3 * 24 + 4);  // row padding
    msg.data().assign(2 * msg.row_step(), 0);
    for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 3; ++c) {
            uint8_t* p = msg.data().data() + r * msg.row_step() + c * 24;
            const uint16_t in = static_cast<uint16_t>(100 * r + c);
            const double z = 1.5 * c;
            const float y = -2.f * r, x = 10.f + c;
            std::memcpy(p, &in, 2);
            std::memcpy(p + 2, &z, 8);
            std::memcpy(p + 14, &y, 4);
            std::memcpy(p + 18, &x, 4);
        }
    }
    auto back = CloudFromMsg(msg);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ASSERT_EQ(back->size(), 6u);
    EXPECT_EQ((*back)[4].x, 11.f);
    EXPECT_EQ((*back)[4].y, -2.f);
    EXPECT_EQ((*back)[4].z, 1.5f);
    EXPECT_EQ((*back)[4].intensity, 101.f);
}

// All FLOAT32 (CloudFromMsg's fast path) at odd, unaligned offsets over two padded rows, and
// the same values with z as FLOAT64 (the general path): the same points, a NaN skipped by both.
TEST(CloudConvert, FloatFastPathMatchesTheGeneralPath) {
    auto make = [](bool z_double) {
        sensor_msgs::msg::PointCloud2 msg;
        msg.fields({Field("y", 1, 7), Field("x", 5, 7), Field("intensity", 9, 7),
                    Field("z", 13, z_double ? 8 : 7)});
        msg.point_step(21);
        msg.height(2);
        msg.width(4);
        msg.row_step(4 * 21 + 3);
        msg.data().assign(2 * msg.row_step(), 0xAB);
        for (int r = 0; r < 2; ++r) {
            for (int c = 0; c < 4; ++c) {
                uint8_t* p = msg.data().data() + r * msg.row_step() + c * 21;
                const float x = 1.f + c, y = -3.f * r, i = 0.25f * c;
                const float z =
                    (r == 1 && c == 2) ? std::numeric_limits<float>::quiet_NaN() : 0.5f * (r + c);
                std::memcpy(p + 1, &y, 4);
                std::memcpy(p + 5, &x, 4);
                std::memcpy(p + 9, &i, 4);
                if (z_double) {
                    const double zd = z;
                    std::memcpy(p + 13, &zd, 8);
                } else {
                    std::memcpy(p + 13, &z, 4);
                }
            }
        }
        return msg;
    };
    auto fast = CloudFromMsg(make(false));
    auto general = CloudFromMsg(make(true));
    ASSERT_TRUE(fast.ok()) << fast.status().ToString();
    ASSERT_TRUE(general.ok()) << general.status().ToString();
    ASSERT_EQ(fast->size(), 7u);
    ASSERT_EQ(general->size(), 7u);
    for (size_t k = 0; k < 7; ++k) {
        EXPECT_EQ((*fast)[k].x, (*general)[k].x);
        EXPECT_EQ((*fast)[k].y, (*general)[k].y);
        EXPECT_EQ((*fast)[k].z, (*general)[k].z);
        EXPECT_EQ((*fast)[k].intensity, (*general)[k].intensity);
    }
    EXPECT_EQ((*fast)[6].x, 4.f);  // row 1, column 3: after the skipped NaN
    EXPECT_EQ((*fast)[6].y, -3.f);
    EXPECT_EQ((*fast)[6].z, 2.f);
    EXPECT_EQ((*fast)[6].intensity, 0.75f);
}

TEST(CloudConvert, NonFinitePointsAreSkipped) {
    auto cloud = MakeCloud(5);
    cloud[2].x = std::numeric_limits<float>::quiet_NaN();
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(cloud, msg);
    auto back = CloudFromMsg(msg);
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back->size(), 4u);
}

TEST(CloudConvert, TheUsualLayoutIsViewedInPlace) {
    auto cloud = MakeCloud(50);
    cloud[3].z = std::numeric_limits<float>::quiet_NaN();
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(cloud, msg);
    auto view = msgconv::CloudViewOfMsg(msg);
    ASSERT_TRUE(view.ok()) << view.status().ToString();
    ASSERT_TRUE(view->has_value());
    const PointView points = **view;
    ASSERT_EQ(points.size(), cloud.size());  // non-finite points stay (the map skips them)
    EXPECT_EQ(static_cast<const void*>(points.begin()), msg.data().data());  // no copy
    for (size_t i = 0; i < cloud.size(); ++i) {
        if (i == 3) continue;
        EXPECT_EQ(points[i].x, cloud[i].x);
        EXPECT_EQ(points[i].y, cloud[i].y);
        EXPECT_EQ(points[i].z, cloud[i].z);
        EXPECT_EQ(points[i].intensity, cloud[i].intensity);
    }
}

TEST(CloudConvert, OtherLayoutsAreNotViewedAndMalformedOnesAreRefused) {
    // PCL's padded XYZI (point_step 32): converted, not viewed.
    pcl::PointCloud<pcl::PointXYZI> pcl_cloud;
    for (int i = 0; i < 10; ++i) pcl_cloud.push_back(pcl::PointXYZI(float(i)));
    sensor_msgs::msg::PointCloud2 padded;
    client::PackCloud(pcl_cloud, padded);
    auto view = msgconv::CloudViewOfMsg(padded);
    ASSERT_TRUE(view.ok());
    EXPECT_FALSE(view->has_value());
    // Fields in another order: not viewed either.
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(MakeCloud(4), msg);
    auto fields = msg.fields();
    std::swap(fields[0].name(), fields[1].name());
    msg.fields(fields);
    view = msgconv::CloudViewOfMsg(msg);
    ASSERT_TRUE(view.ok());
    EXPECT_FALSE(view->has_value());
    // Data shorter than declared: the same refusal as the conversion.
    CloudToMsg(MakeCloud(4), msg);
    msg.data().resize(msg.data().size() - 1);
    EXPECT_EQ(msgconv::CloudViewOfMsg(msg).status().code(), StatusCode::kBadInput);
    EXPECT_EQ(CloudFromMsg(msg).status().code(), StatusCode::kBadInput);
}

TEST(CloudConvert, RejectsMissingXYZ) {
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(MakeCloud(3), msg);
    auto fields = msg.fields();
    fields[1].name("q");
    msg.fields(fields);
    ExpectBadInput(CloudFromMsg(msg).status(), "'y'");
}

TEST(CloudConvert, RejectsShortData) {
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(MakeCloud(3), msg);
    msg.data().pop_back();
    ExpectBadInput(CloudFromMsg(msg).status(), "height*row_step");
}

// A cloud without points but with billions of rows (width 0): refused at once, not walked.
TEST(CloudConvert, RejectsAHugeHeightEvenWithoutPoints) {
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(MakeCloud(3), msg);
    msg.width(0);
    msg.height(0xF9000001u);
    msg.row_step(0);
    ExpectBadInput(CloudFromMsg(msg).status(), "cloud.height");
    msg.height(0);
    msg.width(0xF9000001u);
    ExpectBadInput(CloudFromMsg(msg).status(), "cloud.width");
}

TEST(CloudConvert, RejectsFieldOutsidePoint) {
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(MakeCloud(3), msg);
    auto fields = msg.fields();
    fields[3].offset(14);
    msg.fields(fields);
    ExpectBadInput(CloudFromMsg(msg).status(), "point_step");
}

TEST(CloudConvert, RejectsRowStepShorterThanRow) {
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(MakeCloud(3), msg);
    msg.row_step(47);
    ExpectBadInput(CloudFromMsg(msg).status(), "row_step");
}

TEST(CloudConvert, RejectsIntegerXYZ) {
    sensor_msgs::msg::PointCloud2 msg;
    CloudToMsg(MakeCloud(3), msg);
    auto fields = msg.fields();
    fields[0].datatype(5);
    msg.fields(fields);
    ExpectBadInput(CloudFromMsg(msg).status(), "FLOAT32");
}

CameraIntrinsics MakeIntrinsics() {
    CameraIntrinsics k;
    k.width = 640;
    k.height = 480;
    k.K << 500, 0, 320.5, 0, 510, 240.25, 0, 0, 1;
    k.distortion = {-0.1, 0.01, 0.001, -0.002, 0.0};
    return k;
}

TEST(IntrinsicsConvert, RoundTrip) {
    const auto k = MakeIntrinsics();
    sensor_msgs::msg::CameraInfo msg;
    msgconv::IntrinsicsToMsg(k, msg);
    EXPECT_EQ(msg.p()[2], 320.5);
    EXPECT_EQ(msg.p()[3], 0.0);
    auto back = msgconv::IntrinsicsFromMsg(msg);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->width, 640);
    EXPECT_EQ(back->height, 480);
    EXPECT_TRUE(back->K.isApprox(k.K));
    EXPECT_EQ(back->distortion, k.distortion);
    EXPECT_EQ(back->distortion_model, "plumb_bob");
}

TEST(IntrinsicsConvert, RejectsNonFiniteAndBadMatrices) {
    sensor_msgs::msg::CameraInfo msg;
    msgconv::IntrinsicsToMsg(MakeIntrinsics(), msg);
    auto bad = msg;
    bad.k()[2] = std::numeric_limits<double>::infinity();
    ExpectBadInput(msgconv::IntrinsicsFromMsg(bad).status(), "non-finite");
    bad = msg;
    bad.d()[1] = std::numeric_limits<double>::quiet_NaN();
    ExpectBadInput(msgconv::IntrinsicsFromMsg(bad).status(), "non-finite");
    bad = msg;
    bad.k()[0] = 0;
    ExpectBadInput(msgconv::IntrinsicsFromMsg(bad).status(), "focal");
    bad = msg;
    bad.width(0);
    ExpectBadInput(msgconv::IntrinsicsFromMsg(bad).status(), "zero");
    bad = msg;
    bad.d().assign(100000, 0.0);  // a sequence as long as the message allows
    ExpectBadInput(msgconv::IntrinsicsFromMsg(bad).status(), "camera_info.d");
}

TEST(IntrinsicsConvert, OnlyDistortionModelsTheProjectionAppliesAreTaken) {
    sensor_msgs::msg::CameraInfo msg;
    msgconv::IntrinsicsToMsg(MakeIntrinsics(), msg);
    auto fisheye = msg;
    fisheye.distortion_model("equidistant");
    ExpectBadInput(msgconv::IntrinsicsFromMsg(fisheye).status(),
                   "camera_info.distortion_model 'equidistant'");
    auto rational = msg;
    rational.distortion_model("rational_polynomial");
    rational.d({-0.1, 0.01, 0.001, -0.002, 0.0, 0.05, 0.0, 0.0});
    auto r = msgconv::IntrinsicsFromMsg(rational);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->distortion_model, "rational_polynomial");
    EXPECT_EQ(r->distortion.size(), 8u);
    auto long_plumb = msg;  // plumb_bob with a sixth coefficient that would be ignored
    long_plumb.d({-0.1, 0.01, 0.001, -0.002, 0.0, 0.05});
    ExpectBadInput(msgconv::IntrinsicsFromMsg(long_plumb).status(), "at most 5");
    auto unnamed = msg;  // no model named, five coefficients: plumb_bob
    unnamed.distortion_model("");
    auto u = msgconv::IntrinsicsFromMsg(unnamed);
    ASSERT_TRUE(u.ok());
    EXPECT_EQ(u->distortion_model, "plumb_bob");
}

TEST(CloudConvert, CheckRefusesAHugeDeclaredPointCountWithoutReading) {
    sensor_msgs::msg::PointCloud2 msg;
    msgconv::CloudToMsg(MakeCloud(3), msg);
    msg.width(0xFFFFFFFFu);
    msg.height(0xFFFFFFFFu);
    ExpectBadInput(msgconv::CheckCloudMsg(msg), "points");
    EXPECT_TRUE([] {
        sensor_msgs::msg::PointCloud2 ok;
        msgconv::CloudToMsg(MakeCloud(3), ok);
        return msgconv::CheckCloudMsg(ok).ok();
    }());
}

TEST(PoseConvert, RoundTrip) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() =
        Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1).normalized()).toRotationMatrix();
    T.translation() << 12.5, -3.25, 0.75;
    auto back = msgconv::PoseFromMsg(msgconv::PoseToMsg(T));
    ASSERT_TRUE(back.ok());
    EXPECT_TRUE(back->isApprox(T, 1e-12));
}

TEST(PoseConvert, RejectsBadQuaternions) {
    auto msg = msgconv::PoseToMsg(Eigen::Isometry3d::Identity());
    msg.orientation().w(0.0);
    ExpectBadInput(msgconv::PoseFromMsg(msg).status(), "zero");
    msg.orientation().w(2.0);
    ExpectBadInput(msgconv::PoseFromMsg(msg).status(), "unit");
    msg.orientation().w(1.0);
    msg.position().x(std::numeric_limits<double>::quiet_NaN());
    ExpectBadInput(msgconv::PoseFromMsg(msg).status(), "non-finite");
}

TEST(TimeConvert, RoundTripIncludingNegative) {
    for (TimestampNs t :
         {TimestampNs{0}, TimestampNs{1700000000123456789}, TimestampNs{-1500000000}}) {
        EXPECT_EQ(msgconv::TimeFromMsg(msgconv::TimeToMsg(t)), t);
    }
    EXPECT_EQ(msgconv::TimeToMsg(-1500000000).nanosec(), 500000000u);
}

}  // namespace
}  // namespace coral
