#pragma once
// Sample IDL messages shared by tests and the fuzz seed writer: a plausible value in every field,
// for a test to spoil one at a time.
#include <string>

#include "coral.h"
#include "idl/convert/MsgConvert.hpp"

namespace coral::testing {

// A ServerStatus of a server with a loaded map, two robots and some traffic behind it.
inline msg::ServerStatus SampleServerStatusMsg(const std::string& server_id = "coral-server") {
    msg::ServerStatus s;
    s.server_id(server_id);
    s.stamp(msgconv::TimeToMsg(1700000000123456789));
    s.uptime_s(12.5);
    s.map_version(4);
    s.num_places(120);
    s.model_fingerprint("0123456789abcdef");
    s.robots({"robot-1", "/fleet/robot_2"});
    s.queue_depth(1);
    s.queue_capacity(64);
    msg::LatencyStats l;
    l.p50_ms(20.f);
    l.p90_ms(30.f);
    l.p99_ms(45.f);
    l.max_ms(50.f);
    l.count(300);
    s.latency(l);
    s.requests_total(310);
    s.rejected_total(10);
    s.max_deadline_ms(60000);
    return s;
}

}  // namespace coral::testing
