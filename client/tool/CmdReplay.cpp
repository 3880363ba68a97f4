// coral-client replay: stream a dataset run as a robot would, querying as it goes.
#include <cstdio>
#include <iostream>
#include <sstream>

#include "client/tool/LiveView.hpp"
#include "client/tool/RobotStream.hpp"
#include "client/tool/ToolCommand.hpp"

namespace coral::clienttool {
namespace {

struct ReplayOptions {
    DdsOptions dds;
    StreamOptions stream;
    std::string dataset, run, robot, map;
    int first = 0;
    int frames = 0;  // 0 = the whole run
    bool ground_truth_poses = false;
    LiveViewOptions view;  // view.dir empty: no views
};

int RunReplay(ReplayOptions& o) {
    o.stream.odometry = !o.ground_truth_poses;
    auto frames = FrameSource::Open(o.dataset, o.run, /*preload=*/false, 0);
    if (!frames.ok())
        return Report(
            o.dds,
            {{"status", ToString(frames.status().code())}, {"message", frames.status().message()}},
            "", frames.status());
    std::optional<PlacePositions> places;
    if (!o.map.empty()) {
        auto p = ReadPlacePositions(o.map);
        if (!p.ok())
            return Report(
                o.dds, {{"status", ToString(p.status().code())}, {"message", p.status().message()}},
                "", p.status());
        places = std::move(p).value();
    }
    if (o.first >= (*frames)->size()) {
        coral::Status s =
            coral::Status::BadInput("--first " + std::to_string(o.first) + " is beyond the run's " +
                                    std::to_string((*frames)->size()) + " frames");
        return Report(o.dds, {{"status", "BAD_INPUT"}, {"message", s.message()}}, "", s);
    }
    const int count = o.frames > 0 ? o.frames : (*frames)->size() - o.first;
    Client client(MakeClientConfig(o.dds));
    if (!client.WaitForServer(std::chrono::milliseconds(o.dds.discovery_ms))) {
        coral::Status s = coral::Status::Timeout("no coral-server found on domain " +
                                                 std::to_string(o.dds.domain));
        return Report(o.dds, {{"status", "TIMEOUT"}, {"message", s.message()}}, "", s);
    }
    auto records = StreamRobot(client, **frames, o.robot, o.first, count, o.stream,
                               places ? &*places : nullptr, nullptr, !o.dds.json);
    nlohmann::json j = Summarize(records);
    j["robot"] = o.robot;
    j["run"] = o.run;
    j["queries"] = nlohmann::json::array();
    for (const auto& r : records) {
        nlohmann::json q = {{"frame", r.frame},
                            {"status", ToString(r.result.status.code())},
                            {"replied", r.result.replied},
                            {"latency_ms", r.result.latency_ms},
                            {"map_version", r.result.map_version},
                            {"hit", r.hit},
                            {"has_positive", r.has_positive},
                            {"position", {r.truth.x(), r.truth.y(), r.truth.z()}}};
        if (!r.result.matches.empty()) {
            const auto& top = r.result.matches[0];
            const Eigen::Vector3d p = top.T_world_place.translation();
            q["top1"] = {{"source_run", top.source_run},
                         {"source_frame", top.source_frame},
                         {"distance", top.distance},
                         {"verified", top.verified},
                         {"position", {p.x(), p.y(), p.z()}}};
        }
        j["queries"].push_back(q);
    }
    std::ostringstream text;
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%s (run %s): %d sent, %d answered, %d lost, recall@1 %.3f, latency p50 %.1f ms "
                  "p99 %.1f ms\n",
                  o.robot.c_str(), o.run.c_str(), j["sent"].get<int>(), j["answered"].get<int>(),
                  j["lost"].get<int>(), j["recall_at_1"].get<double>(),
                  j["latency_ms"]["p50"].get<double>(), j["latency_ms"]["p99"].get<double>());
    text << line;
    if (!o.view.dir.empty()) {
        o.view.odometry = o.stream.odometry;
        auto views = WriteLiveViews(o.dataset, o.run, o.map, records, o.view);
        if (!views.ok()) {
            j["view_error"] = views.status().message();
            return Report(o.dds, j, text.str() + "--view: " + views.status().ToString() + "\n",
                          views.status());
        }
        j["views"] = *views;
        text << *views << " views in " << o.view.dir << "\n";
    }
    const coral::Status status = j["lost"].get<int>() > 0
                                     ? coral::Status::Timeout("some requests got no reply")
                                     : coral::Status::Ok();
    return Report(o.dds, j, text.str(), status);
}

Registration reg{
    "replay", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<ReplayOptions>();
        auto* sub = app.add_subcommand(
            "replay",
            "Stream a dataset run (camera frames, scans with odometry poses) as robot ID, "
            "querying every N frames; prints recall and latency");
        sub->add_option("--dataset", o->dataset,
                        "Dataset folder (coral sim output or KITTI odometry layout)")
            ->required()
            ->check(CLI::ExistingDirectory);
        sub->add_option("--run", o->run, "Run (sequence) name, e.g. 01")->required();
        sub->add_option("--robot", o->robot, "Robot id to publish as")->required();
        sub->add_option("--rate", o->stream.rate_hz, "Frames per second (0 = as fast as possible)")
            ->check(CLI::Range(0.0, 1000.0))
            ->capture_default_str();
        sub->add_option("--first", o->first, "First frame")
            ->check(CLI::NonNegativeNumber)
            ->capture_default_str();
        sub->add_option("--frames", o->frames, "Frames to stream (0 = to the end of the run)")
            ->check(CLI::NonNegativeNumber)
            ->capture_default_str();
        sub->add_flag("--ground-truth-poses", o->ground_truth_poses,
                      "Send ground-truth poses instead of the run's odometry estimate");
        auto* map =
            sub->add_option("--map", o->map,
                            "Map file the server uses, to skip queries with no true place in it "
                            "for recall")
                ->check(CLI::ExistingFile);
        sub->add_option("--view", o->view.dir,
                        "After the run, write one PNG per viewed query to this folder: the query's "
                        "elevation "
                        "image, the top-1 place's from the map, the camera overlay (needs --map)")
            ->needs(map);
        sub->add_option("--view-every", o->view.every, "View every n-th query")
            ->check(CLI::Range(1, 1000000))
            ->capture_default_str();
        AddStreamOptions(sub, o->stream);
        AddDdsOptions(sub, o->dds);
        sub->callback([o, &exit_code] { exit_code = RunReplay(*o); });
    }};

}  // namespace
}  // namespace coral::clienttool
