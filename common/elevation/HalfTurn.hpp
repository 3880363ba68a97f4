#pragma once
// Test-time half turn of a robot-centred observation (FACTS.md section 12: test-time rotation of
// the robot-centred window): the observation a robot at the same spot would build heading the
// other way, as far as the data allows. The elevation window and the projection grid are turned
// by 180 degrees about the robot (a centred window maps onto itself cell for cell); the camera
// image stays what it is, so its colours now lie behind the turned robot. A place seen driving
// the other way is then compared in the orientation the map stored it in.
#include "common/core/Status.hpp"
#include "common/elevation/Observation.hpp"

namespace coral {

// BAD_INPUT for a forward window (elevation.config.forward): it has no cells behind the robot.
Result<PlaceObservation> HalfTurn(const PlaceObservation& observation);

}  // namespace coral
