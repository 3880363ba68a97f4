#include "tools/sim/SimTypes.hpp"

namespace coral::sim {

const char* ToString(ObjectClass c) {
    switch (c) {
        case ObjectClass::kNone:
            return "none";
        case ObjectClass::kGround:
            return "ground";
        case ObjectClass::kBuilding:
            return "building";
        case ObjectClass::kRoof:
            return "roof";
        case ObjectClass::kTreeTrunk:
            return "tree_trunk";
        case ObjectClass::kTreeCrown:
            return "tree_crown";
        case ObjectClass::kPole:
            return "pole";
        case ObjectClass::kLamp:
            return "lamp";
        case ObjectClass::kSign:
            return "sign";
        case ObjectClass::kParkedCar:
            return "parked_car";
        case ObjectClass::kCar:
            return "car";
        case ObjectClass::kPedestrian:
            return "pedestrian";
        case ObjectClass::kWall:
            return "wall";
    }
    return "unknown";
}

const char* ToString(Condition c) {
    switch (c) {
        case Condition::kSun:
            return "sun";
        case Condition::kOvercast:
            return "overcast";
        case Condition::kDawn:
            return "dawn";
        case Condition::kNight:
            return "night";
        case Condition::kSnow:
            return "snow";
    }
    return "unknown";
}

const char* ToString(Season s) {
    switch (s) {
        case Season::kSummer:
            return "summer";
        case Season::kAutumn:
            return "autumn";
        case Season::kWinter:
            return "winter";
    }
    return "unknown";
}

std::string RunCondition::Name() const {
    const bool default_season =
        (condition == Condition::kSnow) ? season == Season::kWinter : season == Season::kSummer;
    std::string name = ToString(condition);
    if (!default_season) name += std::string("-") + ToString(season);
    return name;
}

Result<RunCondition> ParseCondition(const std::string& text) {
    const auto dash = text.find('-');
    const std::string cond = text.substr(0, dash);
    RunCondition rc;
    bool found = false;
    for (Condition c : {Condition::kSun, Condition::kOvercast, Condition::kDawn, Condition::kNight,
                        Condition::kSnow}) {
        if (cond == ToString(c)) rc.condition = c, found = true;
    }
    if (!found)
        return Status::BadInput("unknown condition '" + cond +
                                "' (expected sun, overcast, dawn, night or snow)");
    rc.season = rc.condition == Condition::kSnow ? Season::kWinter : Season::kSummer;
    if (dash != std::string::npos) {
        const std::string season = text.substr(dash + 1);
        found = false;
        for (Season s : {Season::kSummer, Season::kAutumn, Season::kWinter}) {
            if (season == ToString(s)) rc.season = s, found = true;
        }
        if (!found)
            return Status::BadInput("unknown season '" + season + "' in '" + text +
                                    "' (expected summer, autumn or winter)");
    }
    return rc;
}

}  // namespace coral::sim
