#pragma once
// Object classes, conditions and seasons of the synthetic town.
#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "common/core/Status.hpp"

namespace coral::sim {

// Object ids: 0 = nothing (sky / no return), 1 = terrain (roads, sidewalks, grass), static
// objects from 2, dynamic objects (per run) from kFirstDynamicId.
constexpr int32_t kNoObject = 0;
constexpr int32_t kGroundId = 1;
constexpr int32_t kFirstDynamicId = 1 << 24;
inline bool IsDynamicId(int32_t id) { return id >= kFirstDynamicId; }

enum class ObjectClass : uint8_t {
    kNone,
    kGround,
    kBuilding,
    kRoof,
    kTreeTrunk,
    kTreeCrown,
    kPole,
    kLamp,
    kSign,
    kParkedCar,
    kCar,
    kPedestrian,
    kWall
};
const char* ToString(ObjectClass c);

enum class Condition : uint8_t { kSun, kOvercast, kDawn, kNight, kSnow };
enum class Season : uint8_t { kSummer, kAutumn, kWinter };
const char* ToString(Condition c);
const char* ToString(Season s);
// "overcast", "night", "snow", ... optionally with a season: "overcast-winter", "sun-autumn".
// Snow implies winter unless a season is given.
struct RunCondition {
    Condition condition = Condition::kOvercast;
    Season season = Season::kSummer;
    std::string Name() const;  // as parsed back by ParseCondition
};
Result<RunCondition> ParseCondition(const std::string& text);

// Surface appearance of one object (static or dynamic).
struct Material {
    Eigen::Vector3f albedo = Eigen::Vector3f(0.5f, 0.5f, 0.5f);  // linear RGB 0..1
    float reflectivity = 0.3f;                                   // LiDAR return strength 0..1
    // Facade window grid (buildings): 0 = none.
    float floor_height_m = 0.f;
    float window_spacing_m = 0.f;
    float window_width_frac = 0.5f;
    float window_height_frac = 0.5f;
    Eigen::Vector3f window_albedo = Eigen::Vector3f(0.1f, 0.12f, 0.15f);
    Eigen::Vector3f trim_albedo = Eigen::Vector3f(0.8f, 0.8f, 0.8f);  // shop band / sign
    bool shop_band = false;  // coloured band above the ground floor
    float emission = 0.f;    // lamps (night)
};

}  // namespace coral::sim
