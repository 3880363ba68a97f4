#include "server/SessionTable.hpp"

#include <spdlog/spdlog.h>

namespace coral::server {
namespace {

constexpr size_t kMaxRemembered = 1024;

}  // namespace

SessionTable::SessionTable(const SessionLimits& limits, ObservationSourceFactory factory)
    : limits_(limits), factory_(std::move(factory)) {}

Status SessionTable::Refuse(const std::string& robot_id, Status why) {
    const uint64_t seq = ++refused_seq_;
    refused_.insert_or_assign(robot_id, Refusal{why, seq});
    refused_order_.emplace_back(robot_id, seq);
    while (refused_order_.size() > kMaxRemembered) {
        const auto& [id, oldest] = refused_order_.front();
        auto it = refused_.find(id);
        if (it != refused_.end() && it->second.seq == oldest) refused_.erase(it);
        refused_order_.pop_front();
    }
    return why;
}

Result<std::shared_ptr<Session>> SessionTable::Admit(const std::string& robot_id,
                                                     const std::string& owner) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = sessions_.find(robot_id);
    if (it != sessions_.end()) {
        const std::string bound = it->second->owner();
        if (bound == owner) return it->second;
        if (bound.empty()) {
            it->second->set_owner(owner);
            spdlog::info("robot {} is now published by participant {}", robot_id, owner);
            return it->second;
        }
        // Not remembered as a refusal: the robot has a session, its owner's requests work.
        return Status::Denied("robot id '" + robot_id + "' is bound to another participant (" +
                              bound + ")");
    }
    int owned = 0;
    for (const auto& [id, s] : sessions_) owned += s->owner() == owner;
    if (owned >= limits_.max_per_participant) {
        return Refuse(robot_id, Status::Overloaded(
                                    "robot '" + robot_id + "' has no session: its participant " +
                                    "publishes for " + std::to_string(owned) +
                                    " robots already (sessions.max_per_participant)"));
    }
    if (static_cast<int>(sessions_.size()) >= limits_.max_robots) {
        // Displace the longest-quiet session that has never answered a query, if it has had
        // probation_s to do so.
        const auto now = SteadyClock::now();
        const auto probation = std::chrono::duration_cast<SteadyClock::duration>(
            std::chrono::duration<double>(limits_.probation_s));
        auto victim = sessions_.end();
        for (auto s = sessions_.begin(); s != sessions_.end(); ++s) {
            if (s->second->stats().queries > 0 || now - s->second->created() < probation) continue;
            if (victim == sessions_.end() || s->second->last_seen() < victim->second->last_seen())
                victim = s;
        }
        if (victim == sessions_.end()) {
            return Refuse(robot_id, Status::Overloaded("robot '" + robot_id +
                                                       "' has no session: the server holds " +
                                                       std::to_string(limits_.max_robots) +
                                                       " sessions already (sessions.max_robots)"));
        }
        spdlog::warn("session of robot {} (no query answered) displaced by robot {}", victim->first,
                     robot_id);
        Refuse(victim->first,
               Status::Overloaded("robot '" + victim->first +
                                  "' lost its session to a newcomer: it answered no query within " +
                                  "sessions.probation_s and all sessions.max_robots were taken"));
        sessions_.erase(victim);
    }
    auto session = std::make_shared<Session>(robot_id, owner, factory_(), limits_.stamps);
    sessions_.emplace(robot_id, session);
    refused_.erase(robot_id);  // its entry in refused_order_ ages out harmlessly (seq)
    return session;
}

std::shared_ptr<Session> SessionTable::Find(const std::string& robot_id) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = sessions_.find(robot_id);
    return it == sessions_.end() ? nullptr : it->second;
}

std::optional<Status> SessionTable::RefusalOf(const std::string& robot_id) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sessions_.count(robot_id)) return std::nullopt;
    auto it = refused_.find(robot_id);
    if (it == refused_.end()) return std::nullopt;
    return it->second.why;
}

void SessionTable::ReleaseOwner(const std::string& owner) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, s] : sessions_) {
        if (s->owner() == owner) s->set_owner("");
    }
}

std::vector<std::string> SessionTable::ExpireIdle(SteadyClock::time_point before) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> expired;
    for (auto it = sessions_.begin(); it != sessions_.end();) {
        if (it->second->last_seen() < before) {
            expired.push_back(it->first);
            it = sessions_.erase(it);
        } else {
            ++it;
        }
    }
    return expired;
}

std::vector<std::string> SessionTable::Robots() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> robots;
    for (const auto& [id, session] : sessions_) robots.push_back(id);
    return robots;
}

size_t SessionTable::size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return sessions_.size();
}

}  // namespace coral::server
