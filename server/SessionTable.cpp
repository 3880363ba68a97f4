#include "server/SessionTable.hpp"

namespace coral::server {

SessionTable::SessionTable(int max_robots, ObservationSourceFactory factory)
    : max_robots_(max_robots), factory_(std::move(factory)) {}

std::shared_ptr<Session> SessionTable::GetOrCreate(const std::string& robot_id) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = sessions_.find(robot_id);
    if (it != sessions_.end()) return it->second;
    if (static_cast<int>(sessions_.size()) >= max_robots_) return nullptr;
    auto session = std::make_shared<Session>(robot_id, factory_());
    sessions_.emplace(robot_id, session);
    created_.notify_all();
    return session;
}

std::shared_ptr<Session> SessionTable::Find(const std::string& robot_id) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = sessions_.find(robot_id);
    return it == sessions_.end() ? nullptr : it->second;
}

std::shared_ptr<Session> SessionTable::WaitFind(const std::string& robot_id,
                                                SteadyClock::time_point until) const {
    std::unique_lock<std::mutex> lock(mutex_);
    std::shared_ptr<Session> found;
    created_.wait_until(lock, until, [&] {
        auto it = sessions_.find(robot_id);
        if (it != sessions_.end()) found = it->second;
        return found != nullptr;
    });
    return found;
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
