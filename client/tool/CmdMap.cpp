// coral-client load-map | save-map | add-place | map-info | status
#include <iostream>
#include <sstream>

#include "client/tool/ToolCommand.hpp"

namespace coral::clienttool {
namespace {

struct MapOptions {
    DdsOptions dds;
    std::string path;
    std::string robot;
    int timeout_ms = 60000;
};

std::string MapText(const MapResult& r) {
    std::ostringstream out;
    if (r.status.ok()) {
        out << "map version " << r.map_version << ", " << r.num_places << " places";
        if (!r.map_path.empty()) out << ", file " << r.map_path;
        out << ", model " << r.model_fingerprint << "\n";
    }
    return out.str();
}

int RunMapOp(MapOptions& o, const std::string& op) {
    Client client(MakeClientConfig(o.dds));
    if (!client.WaitForServer(std::chrono::milliseconds(o.dds.discovery_ms))) {
        coral::Status s =
            coral::Status::Timeout("no coral-server found on domain " +
                                   std::to_string(o.dds.domain) + " (prefix " + o.dds.prefix + ")");
        return Report(o.dds, {{"status", "TIMEOUT"}, {"message", s.message()}, {"replied", false}},
                      "", s);
    }
    const auto timeout = std::chrono::milliseconds(o.timeout_ms);
    std::future<MapResult> f = op == "load"   ? client.LoadMap(o.path, timeout)
                               : op == "save" ? client.SaveMap(o.path, timeout)
                               : op == "add"  ? client.AddCurrentPlace(o.robot, timeout)
                                              : client.MapInfo(timeout);
    const MapResult r = f.get();
    return Report(o.dds, ToJson(r), MapText(r), r.status);
}

void AddMapCommand(CLI::App& app, int& exit_code, const std::string& name, const std::string& op,
                   const std::string& help) {
    auto options = std::make_shared<MapOptions>();
    auto* sub = app.add_subcommand(name, help);
    if (op == "load" || op == "save") {
        sub->add_option("path", options->path,
                        "Map file (must lie inside the server's allowed_map_dirs)")
            ->required();
    }
    if (op == "add")
        sub->add_option("--robot", options->robot, "Robot whose current place is added")
            ->required();
    sub->add_option("--timeout-ms", options->timeout_ms, "How long to wait for the reply [ms]")
        ->check(CLI::Range(1, 3600000))
        ->capture_default_str();
    AddDdsOptions(sub, options->dds);
    sub->callback([options, op, &exit_code] { exit_code = RunMapOp(*options, op); });
}

Registration load_reg{
    "load-map", [](CLI::App& app, int& code) {
        AddMapCommand(
            app, code, "load-map", "load",
            "Make the server load a map file in the background and swap it in when it is valid");
    }};
Registration save_reg{"save-map", [](CLI::App& app, int& code) {
                          AddMapCommand(
                              app, code, "save-map", "save",
                              "Make the server write its current map to a file atomically");
                      }};
Registration add_reg{"add-place", [](CLI::App& app, int& code) {
                         AddMapCommand(
                             app, code, "add-place", "add",
                             "Add a robot's current place to the server's map (mapping mode)");
                     }};
Registration info_reg{"map-info", [](CLI::App& app, int& code) {
                          AddMapCommand(app, code, "map-info", "info",
                                        "Print the server's current map version, size and file");
                      }};

Registration status_reg{
    "status", [](CLI::App& app, int& exit_code) {
        auto options = std::make_shared<DdsOptions>();
        auto* sub = app.add_subcommand(
            "status", "Print the server's latest ServerStatus (published once a second)");
        AddDdsOptions(sub, *options);
        sub->callback([options, &exit_code] {
            Client client(MakeClientConfig(*options));
            auto s = client.Status(std::chrono::milliseconds(options->discovery_ms));
            if (!s.ok()) {
                exit_code = Report(
                    *options,
                    {{"status", ToString(s.status().code())}, {"message", s.status().message()}},
                    "", s.status());
                return;
            }
            std::ostringstream text;
            text << s->server_id << ": up " << static_cast<int>(s->uptime_s) << " s, map version "
                 << s->map_version << " (" << s->num_places << " places), " << s->robots.size()
                 << " robots, queue " << s->queue_depth << "/" << s->queue_capacity
                 << ", latency p50 " << s->p50_ms << " ms p99 " << s->p99_ms << " ms over "
                 << s->latency_count << " requests, " << s->requests_total << " requests, "
                 << s->rejected_total << " rejected\n";
            exit_code = Report(*options, ToJson(*s), text.str(), coral::Status::Ok());
        });
    }};

}  // namespace
}  // namespace coral::clienttool
