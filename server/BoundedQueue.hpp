#pragma once
// A bounded multi-producer multi-consumer queue. TryPush refuses when full (the caller answers
// OVERLOADED: nothing is dropped silently); PopBatch takes up to n items for one batched call.
#include <condition_variable>
#include <deque>
#include <mutex>
#include <vector>

namespace coral::server {

template <typename T>
class BoundedQueue {
  public:
    explicit BoundedQueue(size_t capacity) : capacity_(capacity) {}

    // False when the queue is full or closed; the item is then left untouched.
    bool TryPush(T& item) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (closed_ || items_.size() >= capacity_) return false;
            items_.push_back(std::move(item));
        }
        ready_.notify_one();
        return true;
    }

    // Pushes past the capacity (an item that was admitted once and comes back, such as a
    // request that waited for its robot's scan); false only when closed.
    bool PushAgain(T& item) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (closed_) return false;
            items_.push_back(std::move(item));
        }
        ready_.notify_one();
        return true;
    }

    // Blocks until at least one item is there (or the queue is closed), then takes up to n.
    // An empty result means closed and drained.
    std::vector<T> PopBatch(size_t n) {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [&] { return closed_ || !items_.empty(); });
        std::vector<T> batch;
        while (!items_.empty() && batch.size() < n) {
            batch.push_back(std::move(items_.front()));
            items_.pop_front();
        }
        return batch;
    }

    // Refuses further pushes and wakes every waiting consumer; what is queued is returned so
    // the owner can still answer it.
    std::vector<T> Close() {
        std::vector<T> rest;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            closed_ = true;
            for (auto& item : items_) rest.push_back(std::move(item));
            items_.clear();
        }
        ready_.notify_all();
        return rest;
    }

    size_t size() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return items_.size();
    }
    size_t capacity() const { return capacity_; }

  private:
    const size_t capacity_;
    mutable std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<T> items_;
    bool closed_ = false;
};

}  // namespace coral::server
