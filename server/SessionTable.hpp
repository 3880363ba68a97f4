#pragma once
// The live robot sessions, created on a robot's first scan or frame and expired after a quiet
// period. Sessions are shared_ptrs so a request being served keeps its session alive.
//
// Admission protects the slots (docs/service.md, "Sessions"): a robot id is bound to the DDS
// participant that first published it (data for it from any other participant is refused
// while the owner is on the domain); one participant holds at most max_per_participant
// sessions; when all max_robots slots are taken, a newcomer displaces the longest-quiet session
// that has never answered a query and is older than probation_s. Refusals are remembered (a
// bounded list) so that a request for a refused robot is answered at once with the reason.
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/Session.hpp"

namespace coral::server {

struct SessionLimits {
    int max_robots = 16;
    int max_per_participant = 8;
    double probation_s = 10.0;
    StampRules stamps;
};

class SessionTable {
  public:
    SessionTable(const SessionLimits& limits, ObservationSourceFactory factory);

    // The robot's session for data published by participant `owner`, created if needed
    // (possibly displacing an idle never-queried one); DENIED (bound to another participant)
    // or OVERLOADED (limits) otherwise, with the reason.
    Result<std::shared_ptr<Session>> Admit(const std::string& robot_id, const std::string& owner);
    std::shared_ptr<Session> Find(const std::string& robot_id) const;
    // Why the robot has no session, when its data was refused recently (and it still has none).
    std::optional<Status> RefusalOf(const std::string& robot_id) const;
    // The participant left the domain: its sessions stay (their maps are kept) but become
    // unbound, so the robot may come back under a new participant.
    void ReleaseOwner(const std::string& owner);
    // Removes sessions not seen since `before`; returns their robot ids.
    std::vector<std::string> ExpireIdle(SteadyClock::time_point before);
    std::vector<std::string> Robots() const;
    size_t size() const;

  private:
    Status Refuse(const std::string& robot_id, Status why);
    const SessionLimits limits_;
    ObservationSourceFactory factory_;
    mutable std::mutex mutex_;
    std::map<std::string, std::shared_ptr<Session>> sessions_;
    struct Refusal {
        Status why;
        uint64_t seq = 0;
    };
    std::map<std::string, Refusal> refused_;  // bounded: the oldest are forgotten first
    std::deque<std::pair<std::string, uint64_t>> refused_order_;
    uint64_t refused_seq_ = 0;
};

}  // namespace coral::server
