#pragma once
// A map overview PNG (`coral map-view`): every place of a reference map as a dot coloured by the
// run it was recorded in, and optionally a robot's queries drawn as lines from where the robot
// truly was to the place it was answered with (green: within the hit radius, red: not; a grey
// cross for a query without an answer), so one picture shows coverage and where recognition fails.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "common/map/PlaceMap.hpp"

namespace coral {

struct QueryLine {
    Eigen::Vector2d query_xy = Eigen::Vector2d::Zero();  // ground truth, map frame [m]
    bool answered = false;                               // an OK reply with a top-1 place
    Eigen::Vector2d match_xy = Eigen::Vector2d::Zero();  // that place's position
    bool hit = false;                                    // match within the hit radius
};

struct MapOverviewConfig {
    std::string title;
    int max_side_px = 1000;  // the longer side of the drawing area
};

// BAD_INPUT when the map has no place, a position is not finite, or the PNG cannot be written.
Status WriteMapOverview(const PlaceMap& map, const std::vector<QueryLine>& queries,
                        const MapOverviewConfig& config, const std::string& png_path);

}  // namespace coral
