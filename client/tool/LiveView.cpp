#include "client/tool/LiveView.hpp"

#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/elevation/DatasetObservation.hpp"
#include "common/elevation/Overlay.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/registration/PlaceGeometry.hpp"

namespace coral::clienttool {
namespace {

constexpr int kCaption = 46;  // pixels of text under each panel

// Grey elevation image (0 = unobserved) in colour, scaled, with up to two caption lines.
cv::Mat Panel(const cv::Mat& grey, int scale, const std::string& line1, const std::string& line2) {
    cv::Mat big, colour;
    cv::resize(grey, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
    cv::applyColorMap(big, colour, cv::COLORMAP_TURBO);
    colour.setTo(cv::Scalar(0, 0, 0), big == 0);
    cv::Mat out(colour.rows + kCaption, colour.cols, CV_8UC3, cv::Scalar(255, 255, 255));
    colour.copyTo(out(cv::Rect(0, 0, colour.cols, colour.rows)));
    cv::putText(out, line1, {6, colour.rows + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
    cv::putText(out, line2, {6, colour.rows + 38}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
    return out;
}

cv::Mat Blank(int side, const std::string& why) {
    return Panel(cv::Mat::zeros(side, side, CV_8UC1), 1, why, "");
}

// Side by side, tops aligned, on white.
cv::Mat Row(const std::vector<cv::Mat>& panels) {
    int w = 0, h = 0;
    for (const cv::Mat& p : panels) w += p.cols + 8, h = std::max(h, p.rows);
    cv::Mat out(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
    int x = 0;
    for (const cv::Mat& p : panels) {
        p.copyTo(out(cv::Rect(x, 0, p.cols, p.rows)));
        x += p.cols + 8;
    }
    return out;
}

std::string Format(const char* fmt, double a, double b = 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, fmt, a, b);
    return buf;
}

}  // namespace

Result<int> WriteLiveViews(const std::string& dataset_dir, const std::string& run,
                           const std::string& map_path, const std::vector<QueryRecord>& records,
                           const LiveViewOptions& o) {
    auto map = LoadPlaceMap(map_path);
    if (!map.ok()) return map.status();
    const GeometryWindow& window = map->geometry_window;
    if (window.rows == 0)
        return Status::BadInput(map_path + " stores no place geometry (format 1): nothing to view");
    auto dataset = Dataset::Open(dataset_dir);
    if (!dataset.ok()) return dataset.status();
    std::error_code ec;
    std::filesystem::create_directories(o.dir, ec);
    if (ec) return Status::BadInput("--view " + o.dir + ": " + ec.message());
    // The map's window and sampling, so the two elevation images compare cell for cell.
    ObservationConfig config;
    config.image = ConfigOf(window);
    config.GrowMapToWindow();
    DatasetObservationOptions options;
    options.accumulate_scans = o.accumulate_scans;
    options.use_odometry = o.odometry;
    const int side = window.rows * o.scale;
    int written = 0;
    for (size_t q = 0; q < records.size(); q += static_cast<size_t>(std::max(1, o.every))) {
        const QueryRecord& r = records[q];
        auto obs = ObservationFromDataset(**dataset, run, r.frame, options, config);
        if (!obs.ok()) return obs.status();
        const ElevationImage* query = ImageForSampling(*obs, window.sampling);
        std::vector<cv::Mat> panels{query ? Panel(query->grey, o.scale,
                                                  r.robot + " frame " + std::to_string(r.frame),
                                                  "query (rebuilt from the dataset)")
                                          : Blank(side, "no query geometry")};
        const PlaceMatchResult* top =
            r.result.status.ok() && !r.result.matches.empty() ? &r.result.matches.front() : nullptr;
        if (top == nullptr) {
            panels.push_back(
                Blank(side, std::string("no answer: ") + ToString(r.result.status.code())));
        } else if (top->place_id < 0 || static_cast<size_t>(top->place_id) >= map->places.size() ||
                   map->places[top->place_id].run != top->source_run ||
                   map->places[top->place_id].frame != top->source_frame) {
            panels.push_back(Blank(side, "top-1 is not in " + map_path));
        } else {
            const Place& place = map->places[top->place_id];
            auto image = DecodePlaceGeometry(place.geometry, window, place.T_world_lidar);
            const double off = (place.T_world_lidar.translation() - r.truth).head<2>().norm();
            const std::string head = "top-1 run " + place.run + " frame " +
                                     std::to_string(place.frame) + Format(", %.1f m away", off);
            const std::string tail = Format("d %.3f", top->distance) +
                                     (top->verified ? ", verified" : ", not verified") +
                                     (r.hit ? " (hit)" : " (miss)");
            panels.push_back(image.ok() ? Panel(image->grey, o.scale, head, tail)
                                        : Blank(side, "top-1 has no stored geometry"));
        }
        cv::Mat overlay = DrawProjectionOverlay(*obs);
        if (!overlay.empty()) {
            cv::resize(overlay, overlay, cv::Size(overlay.cols * side / overlay.rows, side), 0, 0,
                       cv::INTER_AREA);
            cv::Mat framed(side + kCaption, overlay.cols, CV_8UC3, cv::Scalar(255, 255, 255));
            overlay.copyTo(framed(cv::Rect(0, 0, overlay.cols, overlay.rows)));
            cv::putText(framed, "camera with the projected cells", {6, side + 18},
                        cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
            panels.push_back(framed);
        }
        char name[64];
        std::snprintf(name, sizeof name, "-%05d.png", r.frame);
        const std::string path = (std::filesystem::path(o.dir) / (r.robot + name)).string();
        if (!cv::imwrite(path, Row(panels))) return Status::BadInput("cannot write " + path);
        ++written;
    }
    return written;
}

}  // namespace coral::clienttool
