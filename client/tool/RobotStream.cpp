#include "client/tool/RobotStream.hpp"

#include <algorithm>
#include <iostream>
#include <map>
#include <thread>

#include "common/eval/LatencyCdf.hpp"
#include "common/map/PlaceMap.hpp"

namespace coral::clienttool {

namespace {

using SteadyClock = std::chrono::steady_clock;

double Percentile(const std::vector<double>& v, double q) { return NearestRankPercentile(v, q); }

double Mean(const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

}  // namespace

void AddStreamOptions(CLI::App* sub, StreamOptions& o) {
    sub->add_option("--query-every", o.query_every, "Query after every N-th frame")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    sub->add_option("--queries-per-frame", o.queries_per_frame,
                    "Queries sent at once after each such frame (a burst, for load tests)")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    sub->add_option("--k", o.k, "Matches per query")
        ->check(CLI::Range(1, 100))
        ->capture_default_str();
    sub->add_option("--timeout-ms", o.timeout_ms,
                    "A query with no reply by then counts as lost [ms]")
        ->check(CLI::Range(1, 600000))
        ->capture_default_str();
    sub->add_option("--positive-m", o.positive_m,
                    "Top-1 within this distance of the truth is a hit [m]")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
}

Result<std::shared_ptr<FrameSource>> FrameSource::Open(const std::string& dataset_dir,
                                                       const std::string& run, bool preload,
                                                       int max_frames) {
    auto dataset = Dataset::Open(dataset_dir);
    if (!dataset.ok()) return dataset.status();
    auto info = (*dataset)->Run(run);
    if (!info.ok()) return info.status();
    auto source = std::make_shared<FrameSource>();
    source->dataset_ = *dataset;
    source->run_ = run;
    source->truth_ = (*dataset)->PosesWorldLidar(run);
    const int n = max_frames > 0 ? std::min(max_frames, info->num_frames) : info->num_frames;
    if (n <= 0) return Status::BadInput("run " + run + " has no frames");
    for (int i = 0; i < n; ++i) source->indices_.push_back(i);
    if (preload) {
        for (int i = 0; i < n; ++i) {
            auto frame = (*dataset)->Load(run, i, kFrameAll);
            if (!frame.ok()) return frame.status();
            source->preloaded_.push_back(std::move(frame).value());
        }
    }
    return source;
}

Result<Frame> FrameSource::Get(int i) const {
    if (i < 0 || i >= size())
        return Status::BadInput("frame " + std::to_string(i) + " is outside the run");
    if (!preloaded_.empty()) return preloaded_[i];
    return dataset_->Load(run_, indices_[i], kFrameAll);
}

Result<PlacePositions> ReadPlacePositions(const std::string& map_path) {
    auto map = LoadPlaceMap(map_path);
    if (!map.ok()) return map.status();
    PlacePositions positions;
    for (const auto& place : map->places) positions.push_back(place.T_world_lidar.translation());
    return positions;
}

std::vector<QueryRecord> StreamRobot(Client& client, const FrameSource& frames,
                                     const std::string& robot, int first, int count,
                                     const StreamOptions& o, const PlacePositions* places,
                                     const std::atomic<bool>* stop, bool progress) {
    struct Waiting {
        int frame;
        double sent_s;
        Eigen::Vector3d truth;
        std::future<RecognizeResult> future;
    };
    std::vector<Waiting> waiting;
    const int n = frames.size();
    const auto period = o.rate_hz > 0 ? std::chrono::duration<double>(1.0 / o.rate_hz)
                                      : std::chrono::duration<double>(0);
    const auto start = SteadyClock::now();
    // Stamps: the run's own spacing, shifted so that none is 0 and laps keep increasing.
    TimestampNs lap_offset = 1000000000LL, last_stamp = 0;
    for (int step = 0; step < count; ++step) {
        if (stop && stop->load()) break;
        const int index = (first + step) % n;
        auto frame = frames.Get(index);
        if (!frame.ok()) {
            std::cerr << "coral-client: " << robot << ": " << frame.status().ToString() << "\n";
            break;
        }
        TimestampNs stamp = frame->stamp + lap_offset;
        if (stamp <= last_stamp) {  // wrapped around the run
            lap_offset += last_stamp - stamp + 100000000LL;
            stamp = frame->stamp + lap_offset;
        }
        last_stamp = stamp;
        const Eigen::Isometry3d T_world_lidar = (o.odometry && frame->T_world_lidar_odom)
                                                    ? *frame->T_world_lidar_odom
                                                    : frame->T_world_lidar;
        // The scan first: its pose picks the partitions in a fleet (docs/fleet.md), so the camera
        // frame after it reaches the server(s) that pose selects.
        coral::Status s = client.PublishScan(robot, frame->cloud, T_world_lidar, stamp);
        if (!s.ok()) std::cerr << "coral-client: " << robot << ": scan: " << s.ToString() << "\n";
        if (!frame->image.empty()) {
            s = client.PublishCamera(robot, frame->image, frame->intrinsics, frame->T_lidar_camera,
                                     stamp);
            if (!s.ok())
                std::cerr << "coral-client: " << robot << ": camera: " << s.ToString() << "\n";
        }
        if ((step + 1) % std::max(1, o.query_every) == 0) {
            for (int q = 0; q < std::max(1, o.queries_per_frame); ++q)
                waiting.push_back(
                    {index, std::chrono::duration<double>(SteadyClock::now() - start).count(),
                     frame->T_world_lidar.translation(),
                     client.Recognize(robot, o.k, std::chrono::milliseconds(o.timeout_ms))});
        }
        if (progress && (step + 1) % 10 == 0) {
            std::cerr << "\r" << robot << ": " << (step + 1) << "/" << count << " frames"
                      << std::flush;
        }
        if (period.count() > 0) {
            std::this_thread::sleep_until(
                start + std::chrono::duration_cast<SteadyClock::duration>(period * (step + 1)));
        }
    }
    if (progress) std::cerr << "\n";
    std::vector<QueryRecord> records;
    for (auto& w : waiting) {
        QueryRecord r;
        r.robot = robot;
        r.frame = w.frame;
        r.sent_s = w.sent_s;
        r.truth = w.truth;
        r.result = w.future.get();
        r.has_positive = true;
        if (places) {
            r.has_positive = std::any_of(
                places->begin(), places->end(),
                [&](const Eigen::Vector3d& p) { return (p - w.truth).norm() <= o.positive_m; });
        }
        if (r.result.status.ok() && !r.result.matches.empty()) {
            r.hit = (r.result.matches.front().T_world_place.translation() - w.truth).norm() <=
                    o.positive_m;
        }
        records.push_back(std::move(r));
    }
    return records;
}

nlohmann::json Summarize(const std::vector<QueryRecord>& records) {
    int answered = 0, lost = 0, timeouts = 0, errors = 0, ok = 0, scored = 0, hits = 0;
    std::vector<double> latency, queue, elevation, network, search, verify, total, batch, transport;
    std::map<std::string, int> statuses;
    std::map<uint64_t, int> versions;
    for (const auto& r : records) {
        if (!r.result.replied) {
            ++lost;
            continue;
        }
        ++answered;
        latency.push_back(r.result.latency_ms);
        statuses[ToString(r.result.status.code())]++;
        if (r.result.status.code() == StatusCode::kTimeout)
            ++timeouts;
        else if (!r.result.status.ok())
            ++errors;
        if (!r.result.status.ok()) continue;
        ++ok;
        versions[r.result.map_version]++;
        queue.push_back(r.result.server.queue_ms);
        elevation.push_back(r.result.server.elevation_ms);
        network.push_back(r.result.server.network_ms);
        search.push_back(r.result.server.search_ms);
        verify.push_back(r.result.server.verify_ms);
        total.push_back(r.result.server.total_ms);
        // What the server's own clock did not see: DDS transport both ways, (de)serialisation
        // and the client's and server's bookkeeping outside the request's timing.
        transport.push_back(std::max(0.0, r.result.latency_ms - r.result.server.total_ms));
        batch.push_back(r.result.server.batch_size);
        if (r.has_positive) {
            ++scored;
            hits += r.hit ? 1 : 0;
        }
    }
    const double compute = Mean(elevation) + Mean(network) + Mean(search) + Mean(verify);
    nlohmann::json j;
    j["sent"] = records.size();
    j["answered"] = answered;
    j["lost"] = lost;
    j["timeouts"] = timeouts;
    j["errors"] = errors;
    j["ok"] = ok;
    j["statuses"] = statuses;
    j["latency_ms"] = {
        {"p50", Percentile(latency, 0.5)},
        {"p90", Percentile(latency, 0.9)},
        {"p99", Percentile(latency, 0.99)},
        {"max", latency.empty() ? 0.0 : *std::max_element(latency.begin(), latency.end())},
        {"mean", Mean(latency)}};
    j["server_ms"] = {{"queue_mean", Mean(queue)},
                      {"elevation_mean", Mean(elevation)},
                      {"network_mean", Mean(network)},
                      {"search_mean", Mean(search)},
                      {"verify_mean", Mean(verify)},
                      {"total_mean", Mean(total)},
                      {"total_p50", Percentile(total, 0.5)},
                      {"total_p99", Percentile(total, 0.99)},
                      {"batch_mean", Mean(batch)}};
    // Where a tail comes from: each stage's own p99 (of OK replies).
    j["server_ms_p99"] = {{"queue", Percentile(queue, 0.99)},
                          {"elevation", Percentile(elevation, 0.99)},
                          {"network", Percentile(network, 0.99)},
                          {"verify", Percentile(verify, 0.99)}};
    j["transport_ms"] = {{"p50", Percentile(transport, 0.5)},
                         {"p99", Percentile(transport, 0.99)},
                         {"mean", Mean(transport)}};
    // Share of the end-to-end latency the server spent computing (elevation + network + search +
    // verification).
    j["server_compute_share"] = Mean(latency) > 0 ? compute / Mean(latency) : 0.0;
    j["recall_at_1"] = scored > 0 ? static_cast<double>(hits) / scored : 0.0;
    j["scored_queries"] = scored;
    nlohmann::json v = nlohmann::json::object();
    for (const auto& [version, n] : versions) v[std::to_string(version)] = n;
    j["map_versions"] = v;
    return j;
}

}  // namespace coral::clienttool
