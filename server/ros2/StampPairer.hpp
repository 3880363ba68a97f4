#pragma once
// Pairs one robot's clouds with the pose and the camera image nearest their header stamps (ROS 2
// robots publish them on separate topics; docs/ros2.md). A cloud waits until its pose and image
// are decided: when the newest pose (image) is stamped at or after the cloud, no later message
// can be nearer, so the nearest one held is the answer (messages of one stream arrive in stamp
// order). A cloud with no pose within the tolerance is dropped (reported); one with no image
// within it goes on without one (the robot's session keeps its previous frame). When more than
// max_clouds wait (a stream stopped), the oldest is decided with what is there. Each image is
// handed on at most once. A stamp earlier than its stream's newest (a restarted clock, a
// replayed bag) clears every buffer; a repeated stamp is dropped. Not thread-safe.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/core/Types.hpp"

namespace coral::server::ros2 {

struct PairerLimits {
    TimestampNs tolerance_ns = 50000000;  // largest |cloud stamp - pose/image stamp|
    size_t max_clouds = 4;                // clouds waiting for their pose and image
    size_t max_images = 8;                // images held for pairing
    size_t max_poses = 512;               // poses held (odometry often runs at 50-100 Hz)
};

template <typename Cloud, typename Pose, typename Image>
class StampPairer {
  public:
    struct Paired {
        TimestampNs stamp = 0;  // the cloud's
        Cloud cloud;
        TimestampNs pose_stamp = 0;
        Pose pose;
        std::optional<Image> image;
        TimestampNs image_stamp = 0;  // 0 without an image
    };
    struct Dropped {
        const char* what;  // "cloud", "pose", "image"
        TimestampNs stamp;
        std::string why;
    };
    struct Output {
        std::vector<Paired> paired;  // in stamp order
        std::vector<Dropped> dropped;
    };

    explicit StampPairer(PairerLimits limits = {}) : limits_(limits) {}

    // Clouds are never pushed out here: more than max_clouds forces the oldest's decision.
    Output AddCloud(TimestampNs stamp, Cloud cloud) {
        return Add("cloud", clouds_, stamp, std::move(cloud), SIZE_MAX);
    }
    Output AddPose(TimestampNs stamp, Pose pose) {
        return Add("pose", poses_, stamp, std::move(pose), limits_.max_poses);
    }
    Output AddImage(TimestampNs stamp, Image image) {
        return Add("image", images_, stamp, std::move(image), limits_.max_images);
    }
    size_t waiting_clouds() const { return clouds_.size(); }
    void Clear() {
        clouds_.clear();
        poses_.clear();
        images_.clear();
    }

  private:
    template <typename T>
    using Stream = std::deque<std::pair<TimestampNs, T>>;

    template <typename T>
    Output Add(const char* what, Stream<T>& stream, TimestampNs stamp, T item, size_t max_held) {
        Output out;
        if (Admit(what, stamp, stream, out)) {
            stream.push_back({stamp, std::move(item)});
            if (stream.size() > max_held) stream.pop_front();
        }
        Drain(out);
        return out;
    }

    // A stamp must be after its stream's newest; one before it starts every stream over.
    template <typename T>
    bool Admit(const char* what, TimestampNs stamp, const Stream<T>& stream, Output& out) {
        if (stream.empty() || stamp > stream.back().first) return true;
        if (stamp == stream.back().first) {
            out.dropped.push_back({what, stamp, "its stamp repeats the previous one"});
            return false;
        }
        for (const auto& c : clouds_)
            out.dropped.push_back({"cloud", c.first, "a later message's stamp went back in time"});
        Clear();
        return true;
    }

    // Index of the entry nearest `stamp` within the tolerance, or -1.
    template <typename T>
    long Nearest(const Stream<T>& stream, TimestampNs stamp) const {
        long best = -1;
        TimestampNs best_gap = 0;
        for (size_t i = 0; i < stream.size(); ++i) {
            const TimestampNs gap =
                stream[i].first > stamp ? stream[i].first - stamp : stamp - stream[i].first;
            if (gap <= limits_.tolerance_ns && (best < 0 || gap < best_gap)) {
                best = static_cast<long>(i);
                best_gap = gap;
            }
        }
        return best;
    }

    void Drain(Output& out) {
        while (!clouds_.empty()) {
            const TimestampNs stamp = clouds_.front().first;
            const bool forced = clouds_.size() > limits_.max_clouds;
            const bool pose_decided = forced || (!poses_.empty() && poses_.back().first >= stamp);
            const bool image_decided =
                forced || (!images_.empty() && images_.back().first >= stamp);
            if (!pose_decided || !image_decided) return;
            const long pose = Nearest(poses_, stamp);
            if (pose < 0) {
                out.dropped.push_back(
                    {"cloud", stamp,
                     poses_.empty() ? "no pose has arrived" : "no pose within the sync tolerance"});
                clouds_.pop_front();
                continue;
            }
            Paired p;
            p.stamp = stamp;
            p.cloud = std::move(clouds_.front().second);
            p.pose_stamp = poses_[pose].first;
            p.pose = poses_[pose].second;
            clouds_.pop_front();
            if (const long image = Nearest(images_, stamp); image >= 0) {
                p.image_stamp = images_[image].first;
                p.image = std::move(images_[image].second);
                images_.erase(images_.begin(), images_.begin() + image + 1);  // used or older
            }
            // What is older than this cloud by more than the tolerance can pair no later one.
            while (poses_.size() > 1 && poses_.front().first + limits_.tolerance_ns < stamp)
                poses_.pop_front();
            while (!images_.empty() && images_.front().first + limits_.tolerance_ns < stamp)
                images_.pop_front();
            out.paired.push_back(std::move(p));
        }
    }

    const PairerLimits limits_;
    Stream<Cloud> clouds_;
    Stream<Pose> poses_;
    Stream<Image> images_;
};

}  // namespace coral::server::ros2
