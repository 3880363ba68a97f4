#pragma once
// The messages the client receives (RecognizeReply, MapReply, ServerStatus) as its result types.
// A reply comes from whoever writes on the reply topics, so every field is checked: a misbehaving
// or malicious server can make a request fail, never crash the client or hand the caller values
// it could trip over (NaN distances, invalid poses, ids beyond int). The rules per field are in
// docs/service.md ("Replies the client refuses"). No DDS calls and no locks: Client.cpp calls
// these in its reader callbacks and tests/fuzz/*Reply_fuzz.cpp, ServerStatus_fuzz.cpp fuzz them.
#include <cstddef>
#include <cstdint>
#include <string>

#include "client/Client.hpp"
#include "coral.h"

namespace coral::client {

// A reply holds at most the k asked for, and k is 1..100 (RecognizeRequest.k, idl/coral.idl).
constexpr int kMaxReplyMatches = 100;
// A status message is cut to this many bytes ("..." marks the cut).
constexpr size_t kMaxReplyMessageBytes = 4096;
// server_id, robot ids and the model fingerprint (16 hex characters from a model file).
constexpr size_t kMaxReplyNameBytes = 256;
// PlaceMatch.source_run: a run name of a map file is at most this long (common/map/PlaceMap).
constexpr size_t kMaxRunNameBytes = 0xFFFF;
// MapReply.map_path (PATH_MAX; the server refuses longer request paths).
constexpr size_t kMaxMapPathBytes = 4096;
// ServerStatus.robots (a server keeps max_robots sessions, 16 by default).
constexpr size_t kMaxStatusRobots = 4096;

// A reply's status from the wire value and message: the message is cut to
// kMaxReplyMessageBytes; a value that is no StatusCode becomes INTERNAL naming it. (The generated
// StatusCode has the fixed underlying type uint32_t, so the deserializer may store any u32 in it,
// a newer server's codes included.)
Status StatusFromReply(uint32_t code, const std::string& message);

// One match of a reply, or why the client drops it (the message names the field): place_id or
// source_frame beyond int, a distance that is not finite or negative, a confidence that is not
// finite, T_world_place not a pose (non-finite, quaternion not unit within 1e-3), a source_run
// longer than kMaxRunNameBytes. A finite confidence outside 0..1 is clamped into it. An invalid
// T_place_query does not drop the match: it reads as "not registered" (identity, verified false).
Result<PlaceMatchResult> MatchFromMsg(const coral::msg::PlaceMatch& m);

// The reply to a request for k matches from server `server_id` (set on every match and as
// `servers`): replied, request_id, status, matches, map_version, server timing; latency_ms is the
// caller's. More matches than k (at most kMaxReplyMatches) or an unknown status make the result
// INTERNAL naming the field, without matches. A status other than OK keeps no matches. A match
// MatchFromMsg refuses is dropped; the status stays OK and its message says how many were
// dropped and why the first one was. A timing value that is not finite or negative reads as 0,
// so does a batch_size beyond int.
RecognizeResult RecognizeResultFromMsg(const coral::msg::RecognizeReply& m, int k,
                                       const std::string& server_id);

// An unknown status, a model_fingerprint longer than kMaxReplyNameBytes or a map_path longer
// than kMaxMapPathBytes (or either holding a NUL byte) make the result INTERNAL naming the
// field, with no other fields set but `replied`.
MapResult MapResultFromMsg(const coral::msg::MapReply& m);

// The status a server publishes (`received` is the caller's), or why the client ignores it:
// server_id or model_fingerprint longer than kMaxReplyNameBytes or holding a NUL byte, more than
// kMaxStatusRobots robots, a robot id that is empty, longer than kMaxReplyNameBytes or holds a
// NUL byte. uptime_s and latency values that are not finite or negative read as 0.
Result<ServerStatusInfo> ServerStatusFromMsg(const coral::msg::ServerStatus& m);

}  // namespace coral::client
