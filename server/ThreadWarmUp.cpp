#include "server/ThreadWarmUp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "common/map/PlaceStore.hpp"
#include "common/registration/PlaceGeometry.hpp"

namespace coral::server {

namespace {

constexpr double kYardHalfM = 12.0;  // walls at |x|, |y| = 12 m around the first pose
constexpr double kWallTopM = 3.0;
constexpr double kLidarHeightM = 1.73;
constexpr TimestampNs kFirstStamp = 1'000'000'000;
constexpr TimestampNs kSecondStamp = 1'100'000'000;

// Distance along the unit ray (o, d) to the yard's inner walls, or infinity over the top.
double WallDistance(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    double t = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 2; ++axis) {
        if (d[axis] > 0) t = std::min(t, (kYardHalfM - o[axis]) / d[axis]);
        if (d[axis] < 0) t = std::min(t, (-kYardHalfM - o[axis]) / d[axis]);
    }
    return o.z() + t * d.z() <= kWallTopM ? t : std::numeric_limits<double>::infinity();
}

// Distance to an axis-aligned box (slab method), or infinity when the ray misses it.
double BoxDistance(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi) {
    double near = 0.0, far = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 3; ++axis) {
        if (d[axis] == 0.0) {
            if (o[axis] < lo[axis] || o[axis] > hi[axis]) return far;
            continue;
        }
        double a = (lo[axis] - o[axis]) / d[axis], b = (hi[axis] - o[axis]) / d[axis];
        if (a > b) std::swap(a, b);
        near = std::max(near, a);
        far = std::min(far, b);
    }
    return near <= far ? near : std::numeric_limits<double>::infinity();
}

Status AddRobotData(ObservationSource& source, const WarmUpRobot& robot) {
    if (Status s = source.AddScan(robot.cloud, robot.T_world_lidar[0], kFirstStamp, nullptr);
        !s.ok())
        return s;
    if (Status s = source.AddScan(robot.cloud, robot.T_world_lidar[1], kSecondStamp, nullptr);
        !s.ok())
        return s;
    return source.SetCamera(source.PrepareCamera(robot.image, robot.intrinsics), robot.intrinsics,
                            robot.T_lidar_camera, kSecondStamp);
}

// fn fills the report; the time is all of it. An exception becomes INTERNAL.
template <typename Fn>
Result<WarmUpReport> Timed(const char* what, Fn&& fn) {
    const auto start = std::chrono::steady_clock::now();
    WarmUpReport report;
    try {
        if (Status s = fn(report); !s.ok())
            return Status(s.code(), std::string(what) + ": " + s.message());
    } catch (const std::exception& e) {
        return Status::Internal(std::string(what) + ": " + e.what());
    }
    report.ms =
        std::chrono::duration<float, std::milli>(std::chrono::steady_clock::now() - start).count();
    return report;
}

}  // namespace

WarmUpRobot MakeWarmUpRobot() {
    WarmUpRobot robot;
    for (int i = 0; i < 2; ++i) {
        robot.T_world_lidar[i] = Eigen::Isometry3d::Identity();
        robot.T_world_lidar[i].translation() = Eigen::Vector3d(0.5 * i, 0.0, kLidarHeightM);
    }
    // One scan, the same points seen from both poses (the second a little off: enough for the
    // integration's work). A box beside the path so that the yard is not symmetric.
    const Eigen::Vector3d box_lo(4.0, -7.0, 0.0), box_hi(5.5, -6.0, 2.0);
    const Eigen::Vector3d o = robot.T_world_lidar[0].translation();
    constexpr int kBeams = 64, kAzimuths = 1875;
    robot.cloud.reserve(static_cast<size_t>(kBeams) * kAzimuths);
    for (int b = 0; b < kBeams; ++b) {
        const double elevation = (2.0 - 26.8 * b / (kBeams - 1)) * M_PI / 180.0;  // HDL-64
        for (int a = 0; a < kAzimuths; ++a) {
            const double azimuth = 2.0 * M_PI * a / kAzimuths;
            const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth),
                                    std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
            double t = std::min(WallDistance(o, d), BoxDistance(o, d, box_lo, box_hi));
            if (d.z() < 0) t = std::min(t, -o.z() / d.z());  // the ground, z = 0
            if (!std::isfinite(t)) continue;
            const Eigen::Vector3d p = t * d;  // in the LiDAR frame (no rotation)
            robot.cloud.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()),
                                   static_cast<float>(p.z()), 0.5f});
        }
    }
    robot.image.create(480, 640, CV_8UC3);
    cv::RNG rng(7);
    rng.fill(robot.image, cv::RNG::UNIFORM, 0, 256);
    robot.intrinsics.width = 640;
    robot.intrinsics.height = 480;
    robot.intrinsics.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
    // Looking ahead: camera z along the LiDAR's x, camera x to its right, y down.
    robot.T_lidar_camera.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    return robot;
}

Result<WarmUpReport> WarmIngestThread(const ObservationSourceFactory& sources,
                                      const WarmUpRobot& robot) {
    return Timed("warming an ingest thread",
                 [&](WarmUpReport&) { return AddRobotData(*sources(), robot); });
}

Result<WarmUpReport> WarmRecognitionThread(const ObservationSourceFactory& sources,
                                           const DescriptorModel& model, const VerifyConfig& verify,
                                           int max_batch, const WarmUpRobot& robot) {
    return Timed("warming a recognition thread", [&](WarmUpReport& report) -> Status {
        auto source = sources();
        if (Status s = AddRobotData(*source, robot); !s.ok()) return s;
        Result<PlaceObservation> observation = source->Build();
        if (!observation.ok()) return observation.status();
        // Batch 1 and the largest: the network's plans for every size were made at load (on
        // the loading thread); what this thread lacks is its own state and arena pages, which
        // the largest batch sizes for all the smaller ones.
        const int largest = std::max(1, max_batch);
        for (int b : largest > 1 ? std::vector<int>{1, largest} : std::vector<int>{1}) {
            const std::vector<const PlaceObservation*> batch(static_cast<size_t>(b),
                                                             &observation.value());
            if (Result<std::vector<Descriptor>> d = model.Embed(batch); !d.ok()) return d.status();
            report.descriptors += b;
        }
        if (observation->geometry.grey.empty()) return Status::Ok();  // nothing to register
        Result<std::vector<uint8_t>> bytes = EncodePlaceGeometry(observation->geometry);
        if (!bytes.ok()) return bytes.status();
        Place place;
        place.T_world_lidar = observation->T_world_lidar;
        place.geometry = std::move(bytes).value();
        const PlaceStore places(std::vector<Place>{std::move(place)});
        std::vector<MatchResult> matches(1);
        matches[0].place_id = 0;
        VerifyMatches(verify, WindowOf(observation->geometry.config), places, *observation,
                      matches);
        report.verified = matches[0].verified;
        return Status::Ok();
    });
}

}  // namespace coral::server
