#pragma once
// A bounded multi-producer multi-consumer queue. TryPush refuses when full (the caller answers
// OVERLOADED: nothing is dropped silently); PopBatch takes up to n items for one batched call.
// An item wakes the consumer that began waiting last (a stack of waiters): under light load
// one worker serves every request and keeps its core's caches warm for the network and the
// registration, while the others sleep; under load all of them work. (A condition variable
// shared by all wakes them in turn: one robot's queries alternated between the two workers and
// their cores, 0.3 - 0.5 ms slower per query, bench/README.md.)
#include <algorithm>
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
            WakeLatestLocked();
        }
        return true;
    }

    // Pushes past the capacity (an item that was admitted once and comes back, such as a
    // request that waited for its robot's scan); false only when closed.
    bool PushAgain(T& item) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (closed_) return false;
            items_.push_back(std::move(item));
            WakeLatestLocked();
        }
        return true;
    }

    // Blocks until at least one item is there (or the queue is closed), then takes up to n.
    // An empty result means closed and drained.
    std::vector<T> PopBatch(size_t n) {
        std::unique_lock<std::mutex> lock(mutex_);
        while (!closed_ && items_.empty()) {
            // Woken by an item that a consumer arriving meanwhile may have taken: then again.
            Waiter me;
            waiters_.push_back(&me);
            me.cv.wait(lock, [&] { return me.woken || closed_; });
            if (!me.woken) waiters_.erase(std::find(waiters_.begin(), waiters_.end(), &me));
        }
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
            // Under the lock: a waiter cannot leave (and free its Waiter) before it is notified.
            for (Waiter* w : waiters_) w->cv.notify_one();
        }
        return rest;
    }

    size_t size() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return items_.size();
    }
    size_t capacity() const { return capacity_; }
    // Consumers blocked in PopBatch with nothing for them yet.
    size_t waiting() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return waiters_.size();
    }

  private:
    struct Waiter {
        std::condition_variable cv;
        bool woken = false;
    };
    // One item, one consumer: the one on top of the stack (it leaves the stack here).
    void WakeLatestLocked() {
        if (waiters_.empty()) return;
        Waiter* w = waiters_.back();
        waiters_.pop_back();
        w->woken = true;
        w->cv.notify_one();
    }

    const size_t capacity_;
    mutable std::mutex mutex_;
    std::vector<Waiter*> waiters_;  // consumers in PopBatch, the latest last
    std::deque<T> items_;
    bool closed_ = false;
};

}  // namespace coral::server
