#include "common/core/Status.hpp"

#include <stdexcept>

namespace coral {

const char* ToString(StatusCode code) {
    switch (code) {
        case StatusCode::kOk:
            return "OK";
        case StatusCode::kNoMap:
            return "NO_MAP";
        case StatusCode::kNotReady:
            return "NOT_READY";
        case StatusCode::kBadInput:
            return "BAD_INPUT";
        case StatusCode::kOverloaded:
            return "OVERLOADED";
        case StatusCode::kTimeout:
            return "TIMEOUT";
        case StatusCode::kInternal:
            return "INTERNAL";
        case StatusCode::kNotFound:
            return "NOT_FOUND";
        case StatusCode::kDenied:
            return "DENIED";
    }
    return "UNKNOWN";
}

std::string Status::ToString() const {
    if (ok()) return "OK";
    return std::string(coral::ToString(code_)) + ": " + message_;
}

void ThrowIfError(const Status& status) {
    if (!status.ok()) throw std::runtime_error(status.ToString());
}

}  // namespace coral
