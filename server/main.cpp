// coral-server: the place-recognition service (docs/service.md).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <iostream>

#include "common/core/Blas.hpp"
#include "common/core/Version.hpp"
#include "common/net/DescriptorModel.hpp"
#include "server/ConfigReport.hpp"
#include "server/ElevationSource.hpp"
#include "server/ModelLoad.hpp"
#include "server/Server.hpp"

int main(int argc, char** argv) {
    CLI::App app{"coral-server: CORAL-VLAD place recognition over DDS"};
    app.set_version_flag("--version", std::string("coral-server ") + CORAL_VERSION);
    std::string config_path = "configs/server.yaml", model, map, log_level;
    int domain = -1;
    std::vector<std::string> allow_dirs;
    bool check_config = false;
    app.add_option("--config", config_path, "Server YAML config")
        ->check(CLI::ExistingFile)
        ->capture_default_str();
    app.add_option("--model", model, "Model file (overrides the config's model)")
        ->check(CLI::ExistingFile);
    app.add_option("--map", map, "Map file loaded at start-up (overrides the config's map)")
        ->check(CLI::ExistingFile);
    app.add_option("--domain", domain, "DDS domain id (overrides the config)")
        ->check(CLI::Range(0, 232));
    app.add_option("--allow-map-dir", allow_dirs, "Add a folder remote LOAD/SAVE may use (repeat)");
    app.add_option("--log-level", log_level,
                   "trace, debug, info, warn or error (overrides the config)");
    app.add_flag("--check-config", check_config,
                 "Validate the config, load its model and map, print every key resolved as YAML "
                 "and exit (0 valid, 1 with the error); starts no DDS");
    CLI11_PARSE(app, argc, argv);

    // SIGINT/SIGTERM are taken by sigwait below; block them before any thread exists so that
    // every DDS and worker thread inherits the mask.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    coral::WarnIfNotOpenBlas();
    try {
        coral::server::ServerConfig config =
            coral::ValueOrThrow(coral::server::LoadServerConfig(config_path));
        if (!model.empty()) config.model_path = model;
        if (!map.empty()) config.map_path = map;
        if (domain >= 0) config.domain = domain;
        if (!log_level.empty()) config.log_level = log_level;
        config.allowed_map_dirs.insert(config.allowed_map_dirs.end(), allow_dirs.begin(),
                                       allow_dirs.end());
        if (check_config) {
            // stdout holds only the YAML; log lines (a map load) go to stderr.
            spdlog::set_default_logger(spdlog::stderr_color_mt("coral-server"));
            spdlog::set_level(spdlog::level::warn);
            std::cout << coral::ValueOrThrow(coral::server::CheckServerConfig(config));
            return 0;
        }
        coral::ThrowIfError(coral::server::ValidateServerConfig(config));
        spdlog::set_level(spdlog::level::from_str(config.log_level));

        auto loaded = coral::server::LoadServerModel(config);
        if (!loaded.ok()) throw std::runtime_error(loaded.status().ToString());
        std::shared_ptr<const coral::DescriptorModel> descriptor_model = std::move(loaded).value();
        if (descriptor_model->info().precision != "fp32")
            spdlog::info("model_precision {}: descriptors agree with fp32 to cosine {:.6f}",
                         descriptor_model->info().precision,
                         descriptor_model->info().precision_cosine);
        auto sources = coral::ValueOrThrow(
            coral::server::MakeElevationSourceFactory(config, descriptor_model->info()));
        coral::server::Server server(config, descriptor_model, std::move(sources));

        int signal_number = 0;
        sigwait(&signals, &signal_number);
        spdlog::info("{} received, shutting down", signal_number == SIGINT ? "SIGINT" : "SIGTERM");
        server.Stop();
    } catch (const std::exception& e) {
        std::cerr << "coral-server: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
