#include "server/RequestValidator.hpp"

#include <cctype>
#include <cmath>
#include <cstring>

namespace coral::server {

Status ValidateId(const std::string& id, const char* what) {
    if (id.empty()) return Status::BadInput(std::string(what) + " is empty");
    if (id.size() > kMaxIdLength) {
        return Status::BadInput(std::string(what) + " is longer than " +
                                std::to_string(kMaxIdLength) + " characters");
    }
    for (unsigned char c : id) {
        if (!std::isalnum(c) && c != '_' && c != '.' && c != ':' && c != '/' && c != '-') {
            return Status::BadInput(std::string(what) + " '" + id +
                                    "' has a character outside [A-Za-z0-9_.:/-]");
        }
    }
    return Status::Ok();
}

Status ValidateRecognizeRequest(const coral::msg::RecognizeRequest& request, int max_deadline_ms) {
    if (Status s = ValidateId(request.client_id(), "client_id"); !s.ok()) return s;
    if (Status s = ValidateId(request.robot_id(), "robot_id"); !s.ok()) return s;
    if (request.k() < 1 || request.k() > static_cast<uint32_t>(kMaxMatches)) {
        return Status::BadInput("k = " + std::to_string(request.k()) + " is outside 1.." +
                                std::to_string(kMaxMatches));
    }
    if (request.deadline_ms() > static_cast<uint32_t>(max_deadline_ms)) {
        return Status::BadInput("deadline_ms = " + std::to_string(request.deadline_ms()) +
                                " exceeds the server's " + std::to_string(max_deadline_ms) + " ms");
    }
    for (const auto* t : {&request.min_scan_stamp(), &request.min_camera_stamp()}) {
        if (t->sec() < 0 || t->nanosec() >= 1000000000u) {
            return Status::BadInput(
                "min_scan_stamp/min_camera_stamp must be >= 0 with nanosec < 1e9");
        }
    }
    return Status::Ok();
}

uint32_t MapOperationValue(const coral::msg::MapRequest& request) {
    static_assert(sizeof(coral::msg::MapOperation) == sizeof(uint32_t));
    uint32_t value = 0;
    // The non-const op() returns a reference: no load of the enum, only of its bytes.
    std::memcpy(&value, &const_cast<coral::msg::MapRequest&>(request).op(), sizeof(value));
    return value;
}

Status ValidateMapRequest(const coral::msg::MapRequest& request) {
    if (Status s = ValidateId(request.client_id(), "client_id"); !s.ok()) return s;
    const uint32_t op = MapOperationValue(request);
    if (op > coral::msg::MAP_INFO)
        return Status::BadInput("op = " + std::to_string(op) + " is not a map operation");
    switch (request.op()) {
        case coral::msg::MAP_LOAD:
        case coral::msg::MAP_SAVE:
            if (request.path().empty()) return Status::BadInput("map operation needs a path");
            if (request.path().size() > 4096)
                return Status::BadInput("path is longer than 4096 characters");
            if (request.path().find('\0') != std::string::npos)
                return Status::BadInput("path contains a NUL byte");
            return Status::Ok();
        case coral::msg::MAP_ADD_CURRENT:
            return ValidateId(request.robot_id(), "robot_id");
        case coral::msg::MAP_INFO:
            return Status::Ok();
    }
    return Status::Ok();  // not reached: op was checked above
}

Status ValidateCovariance(const std::array<double, 36>& c) {
    for (double v : c) {
        if (!std::isfinite(v)) return Status::BadInput("pose covariance has a non-finite entry");
    }
    for (int i = 0; i < 6; ++i) {
        if (c[i * 6 + i] < 0) return Status::BadInput("pose covariance has a negative variance");
        for (int j = i + 1; j < 6; ++j) {
            const double a = c[i * 6 + j], b = c[j * 6 + i];
            if (std::abs(a - b) > 1e-6 * std::max(1.0, std::max(std::abs(a), std::abs(b)))) {
                return Status::BadInput("pose covariance is not symmetric");
            }
        }
    }
    return Status::Ok();
}

}  // namespace coral::server
