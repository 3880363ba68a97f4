#pragma once
// StatusCode <-> coral::msg::StatusCode, shared by coral-server and the client library.
#include "common/core/Status.hpp"
#include "coral.h"

namespace coral::msgconv {

inline coral::msg::StatusCode StatusCodeToMsg(StatusCode code) {
    switch (code) {
        case StatusCode::kOk:
            return coral::msg::STATUS_OK;
        case StatusCode::kNoMap:
            return coral::msg::STATUS_NO_MAP;
        case StatusCode::kNotReady:
            return coral::msg::STATUS_NOT_READY;
        case StatusCode::kBadInput:
            return coral::msg::STATUS_BAD_INPUT;
        case StatusCode::kOverloaded:
            return coral::msg::STATUS_OVERLOADED;
        case StatusCode::kTimeout:
            return coral::msg::STATUS_TIMEOUT;
        case StatusCode::kInternal:
            return coral::msg::STATUS_INTERNAL;
        case StatusCode::kNotFound:
            return coral::msg::STATUS_NOT_FOUND;
        case StatusCode::kDenied:
            return coral::msg::STATUS_DENIED;
    }
    return coral::msg::STATUS_INTERNAL;
}

// Unknown wire values (a newer server) read as INTERNAL.
inline StatusCode StatusCodeFromMsg(coral::msg::StatusCode code) {
    switch (code) {
        case coral::msg::STATUS_OK:
            return StatusCode::kOk;
        case coral::msg::STATUS_NO_MAP:
            return StatusCode::kNoMap;
        case coral::msg::STATUS_NOT_READY:
            return StatusCode::kNotReady;
        case coral::msg::STATUS_BAD_INPUT:
            return StatusCode::kBadInput;
        case coral::msg::STATUS_OVERLOADED:
            return StatusCode::kOverloaded;
        case coral::msg::STATUS_TIMEOUT:
            return StatusCode::kTimeout;
        case coral::msg::STATUS_INTERNAL:
            return StatusCode::kInternal;
        case coral::msg::STATUS_NOT_FOUND:
            return StatusCode::kNotFound;
        case coral::msg::STATUS_DENIED:
            return StatusCode::kDenied;
    }
    return StatusCode::kInternal;
}

}  // namespace coral::msgconv
