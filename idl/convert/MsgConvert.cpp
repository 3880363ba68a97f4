#include "idl/convert/MsgConvert.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace coral::msgconv {
namespace {

constexpr uint8_t kInt8 = 1, kUint8 = 2, kInt16 = 3, kUint16 = 4, kInt32 = 5, kUint32 = 6,
                  kFloat32 = 7, kFloat64 = 8;

int CvTypeOf(const std::string& encoding) {
    if (encoding == "mono8") return CV_8UC1;
    if (encoding == "mono16") return CV_16UC1;
    if (encoding == "rgb8" || encoding == "bgr8") return CV_8UC3;
    if (encoding == "rgba8" || encoding == "bgra8") return CV_8UC4;
    return -1;
}

double ReadScalar(const uint8_t* p, uint8_t datatype) {
    switch (datatype) {
        case kInt8: {
            int8_t v;
            std::memcpy(&v, p, 1);
            return v;
        }
        case kUint8:
            return *p;
        case kInt16: {
            int16_t v;
            std::memcpy(&v, p, 2);
            return v;
        }
        case kUint16: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            return v;
        }
        case kInt32: {
            int32_t v;
            std::memcpy(&v, p, 4);
            return v;
        }
        case kUint32: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            return v;
        }
        case kFloat32: {
            float v;
            std::memcpy(&v, p, 4);
            return v;
        }
        case kFloat64: {
            double v;
            std::memcpy(&v, p, 8);
            return v;
        }
        default:
            return 0.0;
    }
}

}  // namespace

TimestampNs TimeFromMsg(const builtin_interfaces::msg::Time& t) {
    return static_cast<TimestampNs>(t.sec()) * 1000000000LL + static_cast<TimestampNs>(t.nanosec());
}

builtin_interfaces::msg::Time TimeToMsg(TimestampNs stamp) {
    builtin_interfaces::msg::Time t;
    int64_t sec = stamp / 1000000000LL;
    int64_t nsec = stamp % 1000000000LL;
    if (nsec < 0) {
        nsec += 1000000000LL;
        sec -= 1;
    }
    t.sec(static_cast<int32_t>(sec));
    t.nanosec(static_cast<uint32_t>(nsec));
    return t;
}

int BytesPerPixel(const std::string& encoding) {
    const int type = CvTypeOf(encoding);
    return type < 0 ? 0 : static_cast<int>(CV_ELEM_SIZE(type));
}

Status CheckImageMsg(const sensor_msgs::msg::Image& msg) {
    const int type = CvTypeOf(msg.encoding());
    if (type < 0) {
        return Status::BadInput(
            "image.encoding '" + msg.encoding().substr(0, 32) +
            "' is unknown (expected mono8, mono16, rgb8, bgr8, rgba8 or bgra8)");
    }
    if (msg.width() == 0 || msg.height() == 0) {
        return Status::BadInput("image has zero size (" + std::to_string(msg.width()) + "x" +
                                std::to_string(msg.height()) + ")");
    }
    if (msg.width() > kMaxImageSide || msg.height() > kMaxImageSide) {
        return Status::BadInput("image is " + std::to_string(msg.width()) + "x" +
                                std::to_string(msg.height()) + ", larger than " +
                                std::to_string(kMaxImageSide) + " pixels on a side");
    }
    const uint64_t row_bytes = uint64_t{msg.width()} * CV_ELEM_SIZE(type);
    if (msg.step() < row_bytes) {
        return Status::BadInput("image.step " + std::to_string(msg.step()) +
                                " is shorter than a row (" + std::to_string(row_bytes) + " bytes)");
    }
    // cv::Mat needs rows that start on whole channel values (OpenCV throws otherwise).
    if (msg.step() % CV_ELEM_SIZE1(type) != 0) {
        return Status::BadInput("image.step " + std::to_string(msg.step()) +
                                " is not a multiple of the " + std::to_string(CV_ELEM_SIZE1(type)) +
                                "-byte channel size of " + msg.encoding());
    }
    const uint64_t needed = uint64_t{msg.height()} * msg.step();
    if (msg.data().size() < needed) {
        return Status::BadInput("image.data is " + std::to_string(msg.data().size()) +
                                " bytes, expected height*step = " + std::to_string(needed));
    }
    return Status::Ok();
}

Result<cv::Mat> ImageFromMsg(const sensor_msgs::msg::Image& msg) {
    if (Status s = CheckImageMsg(msg); !s.ok()) return s;
    const int type = CvTypeOf(msg.encoding());
    const bool big_endian_host = false;  // x86 / ARM little endian
    cv::Mat view(static_cast<int>(msg.height()), static_cast<int>(msg.width()), type,
                 const_cast<uint8_t*>(msg.data().data()), msg.step());
    cv::Mat out = view.clone();
    if (CV_ELEM_SIZE1(type) == 2 && (msg.is_bigendian() != 0) != big_endian_host) {
        for (int r = 0; r < out.rows; ++r) {
            auto* row = out.ptr<uint16_t>(r);
            for (int c = 0; c < out.cols; ++c)
                row[c] = static_cast<uint16_t>((row[c] >> 8) | (row[c] << 8));
        }
    }
    return out;
}

Status ImageToMsg(const cv::Mat& image, const std::string& encoding, sensor_msgs::msg::Image& msg) {
    if (image.empty()) return Status::BadInput("image is empty");
    std::string enc = encoding;
    if (enc.empty()) {
        switch (image.type()) {
            case CV_8UC1:
                enc = "mono8";
                break;
            case CV_16UC1:
                enc = "mono16";
                break;
            case CV_8UC3:
                enc = "bgr8";
                break;
            case CV_8UC4:
                enc = "bgra8";
                break;
            default:
                return Status::BadInput("no image encoding for OpenCV type " +
                                        std::to_string(image.type()));
        }
    }
    const int type = CvTypeOf(enc);
    if (type < 0) return Status::BadInput("unknown image encoding '" + enc + "'");
    if (type != image.type()) {
        return Status::BadInput("image type does not match encoding '" + enc + "'");
    }
    msg.height(static_cast<uint32_t>(image.rows));
    msg.width(static_cast<uint32_t>(image.cols));
    msg.encoding(enc);
    msg.is_bigendian(0);
    const size_t row_bytes = static_cast<size_t>(image.cols) * image.elemSize();
    msg.step(static_cast<uint32_t>(row_bytes));
    auto& data = msg.data();
    data.resize(row_bytes * image.rows);
    for (int r = 0; r < image.rows; ++r)
        std::memcpy(data.data() + r * row_bytes, image.ptr(r), row_bytes);
    return Status::Ok();
}

int PointFieldSize(uint8_t datatype) {
    switch (datatype) {
        case kInt8:
        case kUint8:
            return 1;
        case kInt16:
        case kUint16:
            return 2;
        case kInt32:
        case kUint32:
        case kFloat32:
            return 4;
        case kFloat64:
            return 8;
        default:
            return 0;
    }
}

namespace {

struct CloudLayout {
    struct Field {
        int offset = -1;
        uint8_t type = 0;
    };
    Field x, y, z, i;
};

Result<CloudLayout> CloudLayoutOf(const sensor_msgs::msg::PointCloud2& msg) {
    CloudLayout l;
    if (msg.fields().size() > kMaxPointFields)
        return Status::BadInput("cloud.fields has " + std::to_string(msg.fields().size()) +
                                " entries, at most " + std::to_string(kMaxPointFields));
    for (const auto& f : msg.fields()) {
        CloudLayout::Field* dst = f.name() == "x"                                ? &l.x
                                  : f.name() == "y"                              ? &l.y
                                  : f.name() == "z"                              ? &l.z
                                  : (f.name() == "intensity" || f.name() == "i") ? &l.i
                                                                                 : nullptr;
        if (!dst) continue;
        const int size = PointFieldSize(f.datatype());
        if (size == 0)
            return Status::BadInput("point field '" + f.name() + "' has unknown datatype " +
                                    std::to_string(f.datatype()));
        if (uint64_t{f.offset()} + size > msg.point_step()) {
            return Status::BadInput("point field '" + f.name() + "' at offset " +
                                    std::to_string(f.offset()) + " does not fit in point_step " +
                                    std::to_string(msg.point_step()));
        }
        dst->offset = static_cast<int>(f.offset());
        dst->type = f.datatype();
    }
    for (auto [field, name] : {std::pair{&l.x, "x"}, {&l.y, "y"}, {&l.z, "z"}}) {
        if (field->offset < 0)
            return Status::BadInput(std::string("point cloud has no '") + name + "' field");
        if (field->type != kFloat32 && field->type != kFloat64) {
            return Status::BadInput(std::string("point field '") + name +
                                    "' must be FLOAT32 or FLOAT64");
        }
    }
    if (msg.is_bigendian()) return Status::BadInput("big-endian point clouds are not supported");
    if (msg.point_step() == 0) return Status::BadInput("cloud.point_step is 0");
    const uint64_t points = uint64_t{msg.width()} * msg.height();
    if (points > kMaxCloudPoints)
        return Status::BadInput("cloud has " + std::to_string(points) + " points (width*height), " +
                                "at most " + std::to_string(kMaxCloudPoints));
    // Each dimension on its own too: the conversion walks every row, so a cloud of width 0 and
    // height 4e9 (no points, no data) took seconds (found by scripts/fuzz, ScanWithPose).
    for (auto [dim, name] : {std::pair{msg.width(), "width"}, {msg.height(), "height"}}) {
        if (dim > kMaxCloudPoints)
            return Status::BadInput("cloud." + std::string(name) + " is " + std::to_string(dim) +
                                    ", at most " + std::to_string(kMaxCloudPoints));
    }
    const uint64_t row_need = uint64_t{msg.width()} * msg.point_step();
    if (msg.row_step() < row_need) {
        return Status::BadInput("cloud.row_step " + std::to_string(msg.row_step()) +
                                " is shorter than width*point_step = " + std::to_string(row_need));
    }
    const uint64_t needed = uint64_t{msg.height()} * msg.row_step();
    if (msg.data().size() < needed) {
        return Status::BadInput("cloud.data is " + std::to_string(msg.data().size()) +
                                " bytes, expected height*row_step = " + std::to_string(needed));
    }
    return l;
}

}  // namespace

Status CheckCloudMsg(const sensor_msgs::msg::PointCloud2& msg) {
    return CloudLayoutOf(msg).status();
}

namespace {

float LoadFloat(const uint8_t* p) {
    float v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// Every point of the cloud through read(p, point); those with finite x, y and z are kept.
template <typename Read>
LidarCloud ReadPoints(const sensor_msgs::msg::PointCloud2& msg, Read read) {
    LidarCloud cloud(uint64_t{msg.width()} * msg.height());
    size_t n = 0;  // sized once and filled in place: push_back's checks cost a third more
    const uint8_t* base = msg.data().data();
    for (uint32_t r = 0; r < msg.height(); ++r) {
        const uint8_t* p = base + uint64_t{r} * msg.row_step();
        for (uint32_t c = 0; c < msg.width(); ++c, p += msg.point_step()) {
            LidarPoint& pt = cloud[n];
            read(p, pt);
            if (std::isfinite(pt.x) && std::isfinite(pt.y) && std::isfinite(pt.z)) ++n;
        }
    }
    cloud.resize(n);
    return cloud;
}

}  // namespace

Result<LidarCloud> CloudFromMsg(const sensor_msgs::msg::PointCloud2& msg) {
    Result<CloudLayout> layout = CloudLayoutOf(msg);
    if (!layout.ok()) return layout.status();
    const CloudLayout::Field fx = layout->x, fy = layout->y, fz = layout->z, fi = layout->i;
    const bool has_i = fi.offset >= 0;
    // The common layout (all FLOAT32, as CloudToMsg and the usual LiDAR drivers write) without a
    // datatype switch per value: 2.4x faster on a 120,000-point scan (0.42 against 1.0 ms).
    if (fx.type == kFloat32 && fy.type == kFloat32 && fz.type == kFloat32 &&
        (!has_i || fi.type == kFloat32)) {
        return ReadPoints(msg, [&](const uint8_t* p, LidarPoint& pt) {
            pt.x = LoadFloat(p + fx.offset);
            pt.y = LoadFloat(p + fy.offset);
            pt.z = LoadFloat(p + fz.offset);
            pt.intensity = has_i ? LoadFloat(p + fi.offset) : 0.f;
        });
    }
    return ReadPoints(msg, [&](const uint8_t* p, LidarPoint& pt) {
        pt.x = static_cast<float>(ReadScalar(p + fx.offset, fx.type));
        pt.y = static_cast<float>(ReadScalar(p + fy.offset, fy.type));
        pt.z = static_cast<float>(ReadScalar(p + fz.offset, fz.type));
        pt.intensity = has_i ? static_cast<float>(ReadScalar(p + fi.offset, fi.type)) : 0.f;
    });
}

Result<std::optional<PointView>> CloudViewOfMsg(const sensor_msgs::msg::PointCloud2& msg) {
    static_assert(sizeof(LidarPoint) == 16 && offsetof(LidarPoint, intensity) == 12,
                  "LidarPoint must be 4 packed floats");
    constexpr bool kLittleEndianHost = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
    Result<CloudLayout> layout = CloudLayoutOf(msg);
    if (!layout.ok()) return layout.status();
    const CloudLayout::Field fx = layout->x, fy = layout->y, fz = layout->z, fi = layout->i;
    const uint64_t points = uint64_t{msg.width()} * msg.height();
    const uint8_t* data = msg.data().data();
    const bool packed = msg.point_step() == sizeof(LidarPoint) &&
                        (msg.height() <= 1 || msg.row_step() == msg.width() * sizeof(LidarPoint));
    const bool fields = fx.offset == 0 && fx.type == kFloat32 && fy.offset == 4 &&
                        fy.type == kFloat32 && fz.offset == 8 && fz.type == kFloat32 &&
                        fi.offset == 12 && fi.type == kFloat32;
    const bool aligned = reinterpret_cast<uintptr_t>(data) % alignof(LidarPoint) == 0;
    if (!packed || !fields || !aligned || !kLittleEndianHost) return std::optional<PointView>{};
    return std::optional<PointView>(
        PointView(reinterpret_cast<const LidarPoint*>(data), static_cast<size_t>(points)));
}

void CloudToMsg(const LidarCloud& cloud, sensor_msgs::msg::PointCloud2& msg) {
    static_assert(sizeof(LidarPoint) == 16, "LidarPoint must be 4 packed floats");
    std::vector<sensor_msgs::msg::PointField> fields;
    const char* names[] = {"x", "y", "z", "intensity"};
    for (uint32_t i = 0; i < 4; ++i) {
        sensor_msgs::msg::PointField f;
        f.name(names[i]);
        f.offset(4 * i);
        f.datatype(kFloat32);
        f.count(1);
        fields.push_back(f);
    }
    msg.fields(fields);
    msg.height(1);
    msg.width(static_cast<uint32_t>(cloud.size()));
    msg.is_bigendian(false);
    msg.point_step(16);
    msg.row_step(static_cast<uint32_t>(16 * cloud.size()));
    msg.data().resize(16 * cloud.size());
    if (!cloud.empty()) std::memcpy(msg.data().data(), cloud.data(), 16 * cloud.size());
    msg.is_dense(true);
}

Result<CameraIntrinsics> IntrinsicsFromMsg(const sensor_msgs::msg::CameraInfo& msg) {
    if (msg.width() == 0 || msg.height() == 0) {
        return Status::BadInput("camera info has zero image size");
    }
    CameraIntrinsics out;
    out.width = static_cast<int>(msg.width());
    out.height = static_cast<int>(msg.height());
    for (int i = 0; i < 9; ++i) {
        if (!std::isfinite(msg.k()[i]))
            return Status::BadInput("camera matrix K has a non-finite entry");
        out.K(i / 3, i % 3) = msg.k()[i];
    }
    if (!(out.K(0, 0) > 0) || !(out.K(1, 1) > 0)) {
        return Status::BadInput("camera focal lengths must be positive");
    }
    if (out.K(2, 0) != 0 || out.K(2, 1) != 0 || out.K(2, 2) != 1) {
        return Status::BadInput("camera matrix K must have last row 0 0 1");
    }
    if (msg.d().size() > kMaxDistortion)
        return Status::BadInput("camera_info.d has " + std::to_string(msg.d().size()) +
                                " coefficients, at most " + std::to_string(kMaxDistortion));
    for (double d : msg.d()) {
        if (!std::isfinite(d)) return Status::BadInput("distortion has a non-finite coefficient");
    }
    // The models the projection applies (common/elevation/Projection.cpp); any other (fisheye
    // "equidistant", ...) would be projected wrongly without a word, so it is refused.
    const std::string& model = msg.distortion_model();
    const size_t max_d = model == "rational_polynomial" ? 8 : 5;
    if (!model.empty() && model != "plumb_bob" && model != "rational_polynomial")
        return Status::BadInput("camera_info.distortion_model '" + model.substr(0, 40) +
                                "' is not supported (plumb_bob, rational_polynomial; or "
                                "rectify the image and send its camera_info with d empty)");
    for (size_t i = max_d; i < msg.d().size(); ++i)
        if (msg.d()[i] != 0.0)
            return Status::BadInput("camera_info.d has " + std::to_string(msg.d().size()) +
                                    " coefficients; " +
                                    (model.empty() ? std::string("plumb_bob") : model) +
                                    " takes at most " + std::to_string(max_d));
    out.distortion.assign(msg.d().begin(), msg.d().end());
    out.distortion_model = model.empty() ? "plumb_bob" : model;
    return out;
}

void IntrinsicsToMsg(const CameraIntrinsics& in, sensor_msgs::msg::CameraInfo& msg) {
    msg.width(static_cast<uint32_t>(in.width));
    msg.height(static_cast<uint32_t>(in.height));
    msg.distortion_model(in.distortion_model);
    msg.d(in.distortion);
    std::array<double, 9> k{}, r{};
    std::array<double, 12> p{};
    for (int i = 0; i < 9; ++i) k[i] = in.K(i / 3, i % 3);
    r[0] = r[4] = r[8] = 1.0;
    for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) p[row * 4 + col] = in.K(row, col);
    msg.k(k);
    msg.r(r);
    msg.p(p);
}

Result<Eigen::Isometry3d> PoseFromMsg(const geometry_msgs::msg::Pose& msg) {
    const auto& t = msg.position();
    const auto& q = msg.orientation();
    const double vals[] = {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
    for (double v : vals) {
        if (!std::isfinite(v)) return Status::BadInput("pose has a non-finite value");
    }
    Eigen::Quaterniond quat(q.w(), q.x(), q.y(), q.z());
    const double norm = quat.norm();
    if (norm < 1e-6) return Status::BadInput("pose quaternion is zero");
    if (std::abs(norm - 1.0) > 1e-3) {
        return Status::BadInput("pose quaternion is not unit length (norm " + std::to_string(norm) +
                                ")");
    }
    quat.normalize();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = quat.toRotationMatrix();
    T.translation() = Eigen::Vector3d(t.x(), t.y(), t.z());
    return T;
}

geometry_msgs::msg::Pose PoseToMsg(const Eigen::Isometry3d& T) {
    geometry_msgs::msg::Pose msg;
    Eigen::Quaterniond q(T.rotation());
    q.normalize();
    msg.position().x(T.translation().x());
    msg.position().y(T.translation().y());
    msg.position().z(T.translation().z());
    msg.orientation().x(q.x());
    msg.orientation().y(q.y());
    msg.orientation().z(q.z());
    msg.orientation().w(q.w());
    return msg;
}

}  // namespace coral::msgconv
