#include "server/IngestPool.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "server/Guard.hpp"

namespace coral::server {

IngestPool::IngestPool(int threads, int queue_per_robot, int queue_per_thread,
                       std::function<void()> warm_up)
    : queue_per_robot_(static_cast<size_t>(std::max(1, queue_per_robot))),
      queue_per_thread_(static_cast<size_t>(std::max(1, queue_per_thread))) {
    for (int i = 0; i < std::max(1, threads); ++i) {
        lanes_.push_back(std::make_unique<Lane>());
        Lane& lane = *lanes_.back();
        lane.thread = std::thread([this, &lane, warm_up] {
            if (warm_up) RunGuarded("warming an ingest thread", warm_up);
            Run(lane);
        });
    }
}

IngestPool::~IngestPool() { Stop(); }

IngestPool::Task IngestPool::PopOldest(Lane& lane, const std::string& robot) {
    auto it = lane.robots.find(robot);
    Task task = std::move(it->second.front());
    it->second.pop_front();
    --lane.total;
    if (it->second.empty()) {
        lane.robots.erase(it);
        lane.turn.erase(std::find(lane.turn.begin(), lane.turn.end(), robot));
    }
    return task;
}

namespace {
// A robot's queue for one stream; robot ids never hold a NUL (DDS strings end at one).
std::string QueueKey(const std::string& robot_id, int stream) {
    if (stream == 0) return robot_id;
    return robot_id + '\0' + std::to_string(stream);
}
}  // namespace

bool IngestPool::Post(const std::string& robot, std::function<void()> run,
                      std::function<void()> on_drop, int stream) {
    const size_t first = std::hash<std::string>{}(robot) % lanes_.size();
    Lane& lane = *lanes_[(first + static_cast<size_t>(std::max(0, stream))) % lanes_.size()];
    const std::string robot_id = QueueKey(robot, stream);
    std::vector<Task> dropped;
    {
        std::lock_guard<std::mutex> lock(lane.mutex);
        if (lane.stop) {
            dropped.push_back({nullptr, std::move(on_drop)});
        } else {
            auto it = lane.robots.find(robot_id);
            if (it != lane.robots.end() && it->second.size() >= queue_per_robot_)
                dropped.push_back(PopOldest(lane, robot_id));
            if (lane.total >= queue_per_thread_) {
                // The lane is full of other robots' work: drop from the longest queue.
                auto longest = std::max_element(
                    lane.robots.begin(), lane.robots.end(),
                    [](const auto& a, const auto& b) { return a.second.size() < b.second.size(); });
                dropped.push_back(PopOldest(lane, longest->first));
            }
            auto& queue = lane.robots[robot_id];
            if (queue.empty()) lane.turn.push_back(robot_id);
            queue.push_back({std::move(run), std::move(on_drop)});
            ++lane.total;
        }
    }
    lane.ready.notify_one();
    for (Task& task : dropped) {
        dropped_.fetch_add(1);
        if (task.on_drop && !RunGuarded("ingest drop handler", task.on_drop)) failed_.fetch_add(1);
    }
    return dropped.empty();
}

void IngestPool::Stop() {
    for (auto& lane : lanes_) {
        {
            std::lock_guard<std::mutex> lock(lane->mutex);
            lane->stop = true;
        }
        lane->ready.notify_all();
    }
    for (auto& lane : lanes_) {
        if (lane->thread.joinable()) lane->thread.join();
    }
}

size_t IngestPool::pending() const {
    size_t n = 0;
    for (const auto& lane : lanes_) {
        std::lock_guard<std::mutex> lock(lane->mutex);
        n += lane->total;
    }
    return n;
}

void IngestPool::Run(Lane& lane) {
    for (;;) {
        Task task;
        {
            std::unique_lock<std::mutex> lock(lane.mutex);
            lane.ready.wait(lock, [&] { return lane.stop || lane.total > 0; });
            if (lane.total == 0) return;  // stopped and drained
            // The robot whose turn it is gives one task, then goes to the back of the line.
            const std::string robot = lane.turn.front();
            task = PopOldest(lane, robot);
            if (lane.robots.count(robot)) {
                lane.turn.erase(std::find(lane.turn.begin(), lane.turn.end(), robot));
                lane.turn.push_back(robot);
            }
        }
        if (!RunGuarded("ingest task", task.run)) failed_.fetch_add(1);
    }
}

}  // namespace coral::server
