#pragma once
// Topic names shared by coral-server and the client library. Request/reply pairs are two topics
// each (FACTS.md section 5): the reply carries the request's sample identity.
#include <string>

namespace coral::dds {

struct Topics {
    std::string scan;
    std::string camera;
    std::string recognize_request;
    std::string recognize_reply;
    std::string map_request;
    std::string map_reply;
    std::string status;

    // prefix "coral" gives coral/scan, coral/camera, coral/recognize/request, ...
    static Topics WithPrefix(const std::string& prefix) {
        const std::string p = prefix.empty() ? std::string() : prefix + "/";
        return {p + "scan",
                p + "camera",
                p + "recognize/request",
                p + "recognize/reply",
                p + "map/request",
                p + "map/reply",
                p + "status"};
    }
};

}  // namespace coral::dds
