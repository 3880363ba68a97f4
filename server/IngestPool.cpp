#include "server/IngestPool.hpp"

#include <algorithm>

namespace coral::server {

IngestPool::IngestPool(int threads, int queue_per_thread)
    : queue_per_thread_(static_cast<size_t>(std::max(1, queue_per_thread))) {
    for (int i = 0; i < std::max(1, threads); ++i) {
        lanes_.push_back(std::make_unique<Lane>());
        Lane& lane = *lanes_.back();
        lane.thread = std::thread([this, &lane] { Run(lane); });
    }
}

IngestPool::~IngestPool() { Stop(); }

bool IngestPool::Post(const std::string& robot_id, std::function<void()> run,
                      std::function<void()> on_drop) {
    Lane& lane = *lanes_[std::hash<std::string>{}(robot_id) % lanes_.size()];
    Task dropped;
    {
        std::lock_guard<std::mutex> lock(lane.mutex);
        if (lane.stop) {
            dropped.on_drop = std::move(on_drop);
        } else {
            if (lane.tasks.size() >= queue_per_thread_) {
                dropped = std::move(lane.tasks.front());
                lane.tasks.pop_front();
            }
            lane.tasks.push_back({std::move(run), std::move(on_drop)});
        }
    }
    lane.ready.notify_one();
    if (!dropped.on_drop) return true;
    dropped_.fetch_add(1);
    dropped.on_drop();
    return false;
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
        n += lane->tasks.size();
    }
    return n;
}

void IngestPool::Run(Lane& lane) {
    for (;;) {
        Task task;
        {
            std::unique_lock<std::mutex> lock(lane.mutex);
            lane.ready.wait(lock, [&] { return lane.stop || !lane.tasks.empty(); });
            if (lane.tasks.empty()) return;  // stopped and drained
            task = std::move(lane.tasks.front());
            lane.tasks.pop_front();
        }
        task.run();
    }
}

}  // namespace coral::server
