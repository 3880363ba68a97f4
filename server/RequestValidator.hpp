#pragma once
// Checks of request fields the message conversions do not cover (ids, k, deadlines, map
// operations). Sensor contents are checked by idl/convert; together they are the only places
// where untrusted message contents are judged, so fuzzing targets these two.
#include <string>

#include "common/core/Status.hpp"
#include "coral.h"

namespace coral::server {

constexpr int kMaxMatches = 100;
constexpr size_t kMaxIdLength = 128;

// Non-empty, at most kMaxIdLength characters of [A-Za-z0-9_.:/-].
Status ValidateId(const std::string& id, const char* what);
Status ValidateRecognizeRequest(const coral::msg::RecognizeRequest& request, int max_deadline_ms);
// The op as the wire carried it. The generated deserializer stores any u32 in the enum and
// reading an enum outside its values is undefined behaviour (UBSan: -fsanitize=enum), so read
// this, not op(), until ValidateMapRequest has passed.
uint32_t MapOperationValue(const coral::msg::MapRequest& request);
Status ValidateMapRequest(const coral::msg::MapRequest& request);
// Pose covariance: finite, non-negative diagonal, symmetric within 1e-6 relative.
Status ValidateCovariance(const std::array<double, 36>& covariance);

}  // namespace coral::server
