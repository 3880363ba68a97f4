#pragma once
// The live robot sessions, created on a robot's first scan or frame and expired after a quiet
// period. Sessions are shared_ptrs so a request being served keeps its session alive.
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/Session.hpp"

namespace coral::server {

class SessionTable {
  public:
    SessionTable(int max_robots, ObservationSourceFactory factory);

    // The robot's session, created if needed; null when max_robots sessions exist already.
    std::shared_ptr<Session> GetOrCreate(const std::string& robot_id);
    std::shared_ptr<Session> Find(const std::string& robot_id) const;
    // Find, waiting until `until` for the session to be created (its first scan in flight).
    std::shared_ptr<Session> WaitFind(const std::string& robot_id,
                                      SteadyClock::time_point until) const;
    // Removes sessions not seen since `before`; returns their robot ids.
    std::vector<std::string> ExpireIdle(SteadyClock::time_point before);
    std::vector<std::string> Robots() const;
    size_t size() const;

  private:
    const int max_robots_;
    ObservationSourceFactory factory_;
    mutable std::mutex mutex_;
    mutable std::condition_variable created_;
    std::map<std::string, std::shared_ptr<Session>> sessions_;
};

}  // namespace coral::server
