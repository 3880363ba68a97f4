// coral-client query: one recognise request for a robot, optionally after publishing a few
// frames of a dataset run as that robot.
#include <iostream>
#include <sstream>

#include "client/tool/RobotStream.hpp"
#include "client/tool/ToolCommand.hpp"

namespace coral::clienttool {
namespace {

struct QueryOptions {
    DdsOptions dds;
    std::string robot;
    int k = 5;
    int timeout_ms = 5000;
    std::string dataset, run;
    int frame = -1;
    int accumulate = 10;
    bool ground_truth_poses = false;
};

int RunQuery(QueryOptions& o) {
    Client client(MakeClientConfig(o.dds));
    if (!client.WaitForServer(std::chrono::milliseconds(o.dds.discovery_ms))) {
        coral::Status s = coral::Status::Timeout("no coral-server found on domain " +
                                                 std::to_string(o.dds.domain));
        return Report(o.dds, {{"status", "TIMEOUT"}, {"message", s.message()}, {"replied", false}},
                      "", s);
    }
    if (!o.dataset.empty()) {
        auto frames = FrameSource::Open(o.dataset, o.run, false, 0);
        if (!frames.ok())
            return Report(o.dds,
                          {{"status", ToString(frames.status().code())},
                           {"message", frames.status().message()}},
                          "", frames.status());
        if (o.frame < 0 || o.frame >= (*frames)->size()) {
            coral::Status s = coral::Status::BadInput("--frame is outside the run");
            return Report(o.dds, {{"status", "BAD_INPUT"}, {"message", s.message()}}, "", s);
        }
        const int first = std::max(0, o.frame - o.accumulate + 1);
        StreamOptions stream;
        stream.rate_hz = 0;
        stream.query_every = 1000000;  // publish only
        stream.odometry = !o.ground_truth_poses;
        StreamRobot(client, **frames, o.robot, first, o.frame - first + 1, stream, nullptr, nullptr,
                    false);
    }
    const RecognizeResult r =
        client.Recognize(o.robot, o.k, std::chrono::milliseconds(o.timeout_ms)).get();
    std::ostringstream text;
    if (r.status.ok()) {
        text << "map version " << r.map_version << ", " << r.latency_ms << " ms (server "
             << r.server.total_ms << " ms: network " << r.server.network_ms << ")\n";
        for (size_t i = 0; i < r.matches.size(); ++i) {
            const auto& m = r.matches[i];
            text << i + 1 << ". place " << m.place_id << " (run " << m.source_run << " frame "
                 << m.source_frame << ") distance " << m.distance << (m.accepted ? " accepted" : "")
                 << "\n";
        }
    }
    return Report(o.dds, ToJson(r), text.str(), r.status);
}

Registration reg{
    "query", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<QueryOptions>();
        auto* sub = app.add_subcommand(
            "query", "Ask the server for the top-k places of a robot's current observation");
        sub->add_option("--robot", o->robot, "Robot id")->required();
        sub->add_option("--k", o->k, "Matches wanted")
            ->check(CLI::Range(1, 100))
            ->capture_default_str();
        sub->add_option("--timeout-ms", o->timeout_ms, "How long to wait for the reply [ms]")
            ->check(CLI::Range(1, 600000))
            ->capture_default_str();
        auto* dataset = sub->add_option("--dataset", o->dataset,
                                        "First publish frames of this dataset as the robot")
                            ->check(CLI::ExistingDirectory);
        sub->add_option("--run", o->run, "Run of --dataset")->needs(dataset);
        sub->add_option("--frame", o->frame, "Last frame to publish before querying")
            ->needs(dataset);
        sub->add_option("--accumulate", o->accumulate, "Frames published up to --frame")
            ->check(CLI::Range(1, 1000))
            ->capture_default_str();
        sub->add_flag("--ground-truth-poses", o->ground_truth_poses,
                      "Publish ground-truth poses instead of the run's odometry estimate");
        AddDdsOptions(sub, o->dds);
        sub->callback([o, &exit_code] {
            if (!o->dataset.empty() && (o->run.empty() || o->frame < 0)) {
                throw CLI::ValidationError("--dataset", "needs --run and --frame");
            }
            exit_code = RunQuery(*o);
        });
    }};

}  // namespace
}  // namespace coral::clienttool
