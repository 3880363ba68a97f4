// coral-client bench: N simulated robots in parallel threads, each its own client, streaming
// and querying at a fixed rate; writes sent/answered/lost and end-to-end latency as JSON.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <cctype>
#include "client/tool/RobotStream.hpp"

#include "client/tool/ToolCommand.hpp"
#include "common/eval/LatencyCdf.hpp"

namespace coral::clienttool {
namespace {

struct BenchOptions {
    DdsOptions dds;
    StreamOptions stream;
    std::string dataset, run, map, out, plot, csv;
    std::string robot_prefix;  // robots are <prefix>-r0, -r1, ... ("" = bench<pid>)
    int robots = 1;
    double duration_s = 10.0;
    double warmup_s = 0.0;  // queries sent before this are summarised apart ("joining")
    // together: every robot's frames at the same instants (the worst case for the server);
    // spread: robot i starts i / robots of a frame period later, as robots that were not
    // started by one command would be.
    std::string phase = "together";
    int max_frames = 200;  // preloaded frames (memory: about 3 MB each for HDL-64 + 640x480)
};

// "" when the folder `path` would be written in exists (or is the current one), else the error.
std::string MissingFolderOf(const std::string& path) {
    const std::filesystem::path dir = std::filesystem::path(path).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir))
        return "folder " + dir.string() + " does not exist";
    return "";
}

// One row per query in the order each robot sent them: end to end and the server's stages, so
// that a tail can be placed in time (start-up, a burst) and in a stage (`coral plot` draws it).
Status WriteCsv(const std::string& path, const std::vector<std::vector<QueryRecord>>& per_robot) {
    std::ofstream file(path);
    if (!file) return Status::BadInput("cannot write " + path);
    file << "robot,query,frame,sent_s,status,latency_ms,server_total_ms,queue_ms,elevation_ms,"
            "network_ms,verify_ms,batch\n";
    for (size_t r = 0; r < per_robot.size(); ++r)
        for (size_t q = 0; q < per_robot[r].size(); ++q) {
            const QueryRecord& rec = per_robot[r][q];
            const ServerTiming& t = rec.result.server;
            file << r << ',' << q << ',' << rec.frame << ',' << rec.sent_s << ','
                 << (rec.result.replied ? ToString(rec.result.status.code()) : "LOST") << ','
                 << rec.result.latency_ms << ',' << t.total_ms << ',' << t.queue_ms << ','
                 << t.elevation_ms << ',' << t.network_ms << ',' << t.verify_ms << ','
                 << t.batch_size << '\n';
        }
    if (!file) return Status::BadInput("cannot write " + path);
    return Status::Ok();
}

// Latency CDF of the queries answered OK: all robots, and each robot when there are at most 8.
Status WritePlot(const BenchOptions& o, const std::vector<std::vector<QueryRecord>>& per_robot,
                 const std::string& tag) {
    auto samples = [](const std::string& label, const std::vector<QueryRecord>& records) {
        LatencySamples s{label, {}, records.size()};
        for (const QueryRecord& r : records)
            if (r.result.replied && r.result.status.ok())
                s.latency_ms.push_back(r.result.latency_ms);
        return s;
    };
    std::vector<QueryRecord> all;
    for (const auto& records : per_robot) all.insert(all.end(), records.begin(), records.end());
    std::vector<LatencySamples> series{samples("all robots", all)};
    if (per_robot.size() > 1 && per_robot.size() <= 8)
        for (size_t i = 0; i < per_robot.size(); ++i)
            series.push_back(samples(tag + "-r" + std::to_string(i), per_robot[i]));
    char title[160];
    std::snprintf(title, sizeof title, "coral-client bench: %d robots at %.3g Hz, query every %d",
                  o.robots, o.stream.rate_hz, o.stream.query_every);
    return WriteLatencyCdf(series, title, o.plot);
}

int RunBench(BenchOptions& o) {
    std::cerr << "bench: preloading up to " << o.max_frames << " frames of run " << o.run << "\n";
    auto frames = FrameSource::Open(o.dataset, o.run, /*preload=*/true, o.max_frames);
    if (!frames.ok()) {
        std::cerr << "coral-client: " << frames.status().ToString() << "\n";
        return ExitCodeFor(frames.status());
    }
    std::optional<PlacePositions> places;
    if (!o.map.empty()) {
        auto p = ReadPlacePositions(o.map);
        if (!p.ok()) {
            std::cerr << "coral-client: " << p.status().ToString() << "\n";
            return ExitCodeFor(p.status());
        }
        places = std::move(p).value();
    }
    const int count = std::max(1, static_cast<int>(o.duration_s * o.stream.rate_hz));
    std::vector<std::unique_ptr<Client>> clients;
    // A fixed prefix lets a later run stream as the same robots (scripts/soak's phases).
    const std::string tag =
        o.robot_prefix.empty() ? "bench" + std::to_string(getpid()) : o.robot_prefix;
    for (int i = 0; i < o.robots; ++i) {
        clients.push_back(
            std::make_unique<Client>(MakeClientConfig(o.dds, tag + "-c" + std::to_string(i))));
    }
    for (auto& c : clients) {
        if (!c->WaitForServer(std::chrono::milliseconds(o.dds.discovery_ms))) {
            std::cerr << "coral-client: no coral-server found on domain " << o.dds.domain << "\n";
            return 4;
        }
    }
    std::cerr << "bench: " << o.robots << " robots x " << count << " frames at " << o.stream.rate_hz
              << " Hz\n";
    std::vector<std::vector<QueryRecord>> per_robot(o.robots);
    std::vector<std::thread> threads;
    const auto start = std::chrono::steady_clock::now();
    const double period_s = 1.0 / o.stream.rate_hz;
    for (int i = 0; i < o.robots; ++i) {
        threads.emplace_back([&, i] {
            if (o.phase == "spread")
                std::this_thread::sleep_for(std::chrono::duration<double>(period_s * i / o.robots));
            const int first = i * (*frames)->size() / o.robots;
            per_robot[i] =
                StreamRobot(*clients[i], **frames, tag + "-r" + std::to_string(i), first, count,
                            o.stream, places ? &*places : nullptr, nullptr, false);
        });
    }
    for (auto& t : threads) t.join();
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // The first --warmup seconds of every robot apart: a robot's first samples open its DDS
    // connections (hundreds of milliseconds once), which is joining, not the steady state.
    std::vector<std::vector<QueryRecord>> steady(o.robots);
    std::vector<QueryRecord> all, joining;
    nlohmann::json robots = nlohmann::json::array();
    for (int i = 0; i < o.robots; ++i) {
        for (const QueryRecord& r : per_robot[i])
            (r.sent_s < o.warmup_s ? joining : steady[i]).push_back(r);
        nlohmann::json r = Summarize(steady[i]);
        r["robot"] = tag + "-r" + std::to_string(i);
        robots.push_back(r);
        all.insert(all.end(), steady[i].begin(), steady[i].end());
    }
    nlohmann::json j = Summarize(all);
    const nlohmann::json joined = Summarize(joining);  // all zeros without --warmup
    j["warmup_s"] = o.warmup_s;
    if (o.warmup_s > 0) j["joining"] = joined;
    j["robots"] = o.robots;
    j["phase"] = o.phase;
    j["rate_hz"] = o.stream.rate_hz;
    j["duration_s"] = o.duration_s;
    j["wall_s"] = wall_s;
    // Replies of the whole run (joining too) over its wall time.
    const int answered_all = j["answered"].get<int>() + joined["answered"].get<int>();
    j["throughput_qps"] = wall_s > 0 ? answered_all / wall_s : 0.0;
    j["query_every"] = o.stream.query_every;
    j["queries_per_frame"] = o.stream.queries_per_frame;
    j["per_robot"] = robots;
    auto status = clients.front()->Status(std::chrono::milliseconds(2000));
    if (status.ok()) j["server_status"] = ToJson(*status);
    if (!o.out.empty()) {
        std::ofstream file(o.out);
        if (!file) {
            std::cerr << "coral-client: cannot write " << o.out << "\n";
            return 1;
        }
        file << j.dump(2) << "\n";
    }
    if (!o.csv.empty()) {
        if (Status s = WriteCsv(o.csv, per_robot); !s.ok()) {
            std::cerr << "coral-client: --csv: " << s.ToString() << "\n";
            return 1;
        }
    }
    Status plotted = Status::Ok();
    if (!o.plot.empty()) {
        plotted = WritePlot(o, steady, tag);
        if (!plotted.ok())
            std::cerr << "coral-client: --plot: " << plotted.ToString() << "\n";
        else
            std::cerr << "bench: latency CDF in " << o.plot << "\n";
    }
    std::printf(
        "bench: %d robots, sent %d, answered %d, lost %d, timeouts %d, errors %d, latency p50 %.1f "
        "p90 %.1f "
        "p99 %.1f max %.1f ms, transport p50 %.1f ms, server compute share %.2f, recall@1 %.3f\n",
        o.robots, j["sent"].get<int>(), j["answered"].get<int>(), j["lost"].get<int>(),
        j["timeouts"].get<int>(), j["errors"].get<int>(), j["latency_ms"]["p50"].get<double>(),
        j["latency_ms"]["p90"].get<double>(), j["latency_ms"]["p99"].get<double>(),
        j["latency_ms"]["max"].get<double>(), j["transport_ms"]["p50"].get<double>(),
        j["server_compute_share"].get<double>(), j["recall_at_1"].get<double>());
    const int lost = j["lost"].get<int>() + joined["lost"].get<int>();
    if (o.warmup_s > 0) {
        const nlohmann::json& w = joined;
        std::printf(
            "bench: first %.3g s of each robot (joining): sent %d, answered %d, lost %d, "
            "latency p50 %.1f max %.1f ms\n",
            o.warmup_s, w["sent"].get<int>(), w["answered"].get<int>(), w["lost"].get<int>(),
            w["latency_ms"]["p50"].get<double>(), w["latency_ms"]["max"].get<double>());
    }
    if (!plotted.ok()) return 1;
    return lost == 0 ? 0 : 4;
}

Registration reg{
    "bench", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<BenchOptions>();
        auto* sub = app.add_subcommand(
            "bench", "Latency test: N robots stream a run in parallel and query at a fixed rate");
        sub->add_option("--dataset", o->dataset, "Dataset folder")
            ->required()
            ->check(CLI::ExistingDirectory);
        sub->add_option("--run", o->run, "Run the robots stream (each starts at a different frame)")
            ->required();
        sub->add_option("--robots", o->robots, "Simulated robots")
            ->check(CLI::Range(1, 64))
            ->capture_default_str();
        sub->add_option("--rate", o->stream.rate_hz, "Frames per second per robot")
            ->check(CLI::Range(0.1, 1000.0))
            ->capture_default_str();
        sub->add_option("--duration", o->duration_s, "Seconds to stream")
            ->check(CLI::Range(0.1, 3600.0))
            ->capture_default_str();
        sub->add_option("--json", o->out, "Write the results to this JSON file");
        sub->add_option("--phase", o->phase,
                        "together: all robots' frames at the same instants (the server's worst "
                        "case); spread: robot i starts i/N of a frame period after robot 0")
            ->check(CLI::IsMember({"together", "spread"}))
            ->capture_default_str();
        sub->add_option("--warmup", o->warmup_s,
                        "Seconds at each robot's start whose queries are summarised apart "
                        "(`joining` in the JSON: a robot's first samples open its DDS "
                        "connections) and left out of the main figures")
            ->check(CLI::Range(0.0, 3600.0))
            ->capture_default_str();
        sub->add_option("--csv", o->csv,
                        "Write one row per query (robot, query, frame, sent_s, status, end-to-end "
                        "and server stage milliseconds, batch) to this CSV file")
            ->check(CLI::Validator(MissingFolderOf, "CSV"));
        sub->add_option("--plot", o->plot,
                        "Write the latency CDF (all robots and each of up to 8) to this PNG")
            ->check(CLI::Validator(
                [](const std::string& p) -> std::string {
                    if (std::filesystem::path(p).extension() != ".png")
                        return "must name a .png file";
                    return MissingFolderOf(p);
                },
                "PNG"));
        sub->add_option("--robot-prefix", o->robot_prefix,
                        "Robot ids <prefix>-r0, -r1, ... (default bench<pid>): the same prefix "
                        "in a later run streams as the same robots")
            ->check(CLI::Validator(
                [](const std::string& p) -> std::string {
                    if (p.empty() || p.size() > 100) return "1 to 100 characters";
                    for (unsigned char c : p)
                        if (!std::isalnum(c) && std::string("_.:/-").find(c) == std::string::npos)
                            return "only [A-Za-z0-9_.:/-] (robot id characters)";
                    return "";
                },
                "ROBOT-ID-PREFIX"));
        sub->add_option("--max-frames", o->max_frames, "Frames preloaded from the run")
            ->check(CLI::Range(1, 100000))
            ->capture_default_str();
        sub->add_option("--map", o->map,
                        "Map file the server uses, to skip queries with no true place for recall")
            ->check(CLI::ExistingFile);
        AddStreamOptions(sub, o->stream);
        AddDdsOptions(sub, o->dds, /*json_flag=*/false);
        sub->callback([o, &exit_code] { exit_code = RunBench(*o); });
    }};

}  // namespace
}  // namespace coral::clienttool
