#include "common/eval/MapOverview.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>

#include "common/eval/PlotDraw.hpp"

namespace coral {
namespace {

const cv::Scalar kHit(60, 170, 40), kMiss(40, 40, 220), kUnanswered(150, 150, 150);

// The largest 1-2-5 step at most `limit`.
double RoundLength(double limit) {
    const double p = std::pow(10.0, std::floor(std::log10(limit)));
    for (double m : {5.0, 2.0, 1.0})
        if (m * p <= limit) return m * p;
    return p;
}

}  // namespace

Status WriteMapOverview(const PlaceMap& map, const std::vector<QueryLine>& queries,
                        const MapOverviewConfig& c, const std::string& png_path) {
    if (map.places.empty()) return Status::BadInput("map overview: the map has no place");
    Eigen::Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
    auto extend = [&](const Eigen::Vector2d& p) {
        lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        return p.allFinite();
    };
    for (const Place& p : map.places)
        if (!extend(p.T_world_lidar.translation().head<2>()))
            return Status::BadInput("map overview: a place has a non-finite position");
    for (const QueryLine& q : queries)
        if (!extend(q.query_xy) || (q.answered && !extend(q.match_xy)))
            return Status::BadInput("map overview: a query has a non-finite position");
    const Eigen::Vector2d span = (hi - lo).cwiseMax(Eigen::Vector2d(10, 10));
    const double scale = std::max(100, c.max_side_px) / span.maxCoeff();  // px per metre
    const int margin = 40, top = 60, legend = 230;
    const int w = static_cast<int>(span.x() * scale) + 2 * margin + legend;
    const int h = static_cast<int>(span.y() * scale) + margin + top + 30;
    cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
    // North up: the map's y grows upwards.
    auto px = [&](const Eigen::Vector2d& p) {
        return cv::Point(margin + static_cast<int>((p.x() - lo.x()) * scale),
                         top + static_cast<int>((hi.y() - p.y()) * scale));
    };
    std::map<std::string, size_t> runs;  // run -> colour index, in order of appearance
    std::map<std::string, int> counts;
    for (const Place& p : map.places) {
        runs.emplace(p.run, runs.size());
        ++counts[p.run];
    }
    for (const Place& p : map.places)
        cv::circle(img, px(p.T_world_lidar.translation().head<2>()), 3, draw::Colour(runs[p.run]),
                   cv::FILLED, cv::LINE_AA);
    int hits = 0, misses = 0, unanswered = 0;
    for (const QueryLine& q : queries) {
        const cv::Point a = px(q.query_xy);
        if (!q.answered) {
            ++unanswered;
            cv::drawMarker(img, a, kUnanswered, cv::MARKER_TILTED_CROSS, 9, 2, cv::LINE_AA);
            continue;
        }
        ++(q.hit ? hits : misses);
        const cv::Scalar colour = q.hit ? kHit : kMiss;
        cv::line(img, a, px(q.match_xy), colour, q.hit ? 1 : 2, cv::LINE_AA);
        cv::circle(img, a, 2, colour, cv::FILLED, cv::LINE_AA);
    }
    char title[256];
    std::snprintf(title, sizeof title, "%s: %zu places", c.title.c_str(), map.places.size());
    draw::Text(img, title, {w / 2, 35}, 0.6, true);
    // Legend: runs, then the query lines.
    int y = top + 10;
    const int x0 = w - legend + 10;
    for (const auto& [run, colour] : runs) {
        cv::circle(img, {x0 + 6, y - 5}, 5, draw::Colour(colour), cv::FILLED, cv::LINE_AA);
        draw::Text(img, "run " + run + ": " + std::to_string(counts[run]) + " places", {x0 + 18, y},
                   0.45);
        y += 22;
        if (y > h - 120) break;  // more runs than room: the rest keep their colours unlabelled
    }
    if (!queries.empty()) {
        y += 10;
        const std::pair<cv::Scalar, std::string> rows[] = {
            {kHit, "hit: " + std::to_string(hits)},
            {kMiss, "miss: " + std::to_string(misses)},
            {kUnanswered, "no answer: " + std::to_string(unanswered)}};
        for (const auto& [colour, text] : rows) {
            cv::line(img, {x0, y - 5}, {x0 + 14, y - 5}, colour, 2, cv::LINE_AA);
            draw::Text(img, text, {x0 + 18, y}, 0.45);
            y += 22;
        }
    }
    // Scale bar: a round length of at most a fifth of the drawing.
    const double bar_m = RoundLength(span.x() / 5);
    const int bar_px = static_cast<int>(bar_m * scale), by = h - 15;
    cv::line(img, {margin, by}, {margin + bar_px, by}, {0, 0, 0}, 2);
    char bar[32];
    std::snprintf(bar, sizeof bar, "%g m", bar_m);
    draw::Text(img, bar, {margin + bar_px + 8, by + 5}, 0.45);
    return draw::WritePng(img, png_path);
}

}  // namespace coral
