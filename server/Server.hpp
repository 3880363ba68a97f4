#pragma once
// coral-server in one object: DDS endpoints, robot sessions, the recognition worker pool, the
// map service and the once-a-second ServerStatus. main() and the tests construct it the same way.
#include <atomic>
#include <condition_variable>
#include <memory>
#include <thread>

#include "common/net/DescriptorModel.hpp"
#include "server/ObservationSource.hpp"
#include "server/ServerConfig.hpp"

namespace coral::server {

struct ServerCounters {
    uint64_t requests_total = 0;    // recognise requests received
    uint64_t rejected_total = 0;    // OVERLOADED + TIMEOUT + BAD_INPUT replies
    uint64_t scans_total = 0;       // scans integrated
    uint64_t scans_refused = 0;     // scans that failed validation or integration
    uint64_t scans_dropped = 0;     // scans and frames dropped because ingest fell behind
    uint64_t sessions_refused = 0;  // sensor messages refused by admission (limits, binding)
};

class Server {
  public:
    // Creates the DDS entities and loads the configured map; throws at start-up on failure.
    Server(const ServerConfig& config, std::shared_ptr<const DescriptorModel> model,
           ObservationSourceFactory sources);
    ~Server();
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    // Stops accepting requests, answers what is queued, and joins every thread. Idempotent.
    void Stop();
    ServerCounters counters() const;
    uint64_t map_version() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace coral::server
