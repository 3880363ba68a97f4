// `coral-server --check-config` as a process: a valid config (with its model and map) prints
// every key resolved and what it checked and exits 0, starting no DDS; a bad key, a bad value, a
// missing model and a map of another model exit non-zero naming what is wrong.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/map/PlaceMap.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/NetConfig.hpp"
#include "common/net/NetYaml.hpp"
#include "server/ServerConfig.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

namespace fs = std::filesystem;

struct Output {
    int rc = 0;
    std::string out;  // stdout
    std::string err;  // stderr
};

class CheckConfig : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = fs::temp_directory_path() / ("coral_check_config_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        auto model =
            DescriptorModel::CreateUntrained(NetConfigToYamlText(test::TinyNetConfig()), 3);
        ASSERT_TRUE(model.ok()) << model.status().ToString();
        model_ = (dir_ / "tiny.coral").string();
        ASSERT_TRUE((*model)->Save(model_).ok());
        info_ = (*model)->info();
        ASSERT_TRUE(SaveMap("a.map", info_.fingerprint, 3).ok());
        ASSERT_TRUE(SaveMap("other.map", "0123456789abcdef", 3).ok());
    }
    static void TearDownTestSuite() { fs::remove_all(dir_); }

    static Status SaveMap(const std::string& name, const std::string& fingerprint, int n) {
        PlaceMap map;
        map.descriptor_dim = info_.descriptor_dim;
        map.model_fingerprint = fingerprint;
        for (int i = 0; i < n; ++i) {
            Place p;
            p.descriptor.assign(info_.descriptor_dim, 0.f);
            p.descriptor[i] = 1.f;
            p.T_world_lidar.translation() << 10.0 * i, 0, 0;
            p.run = "line";
            p.frame = i;
            map.places.push_back(p);
        }
        return SavePlaceMap(map, (dir_ / name).string());
    }
    static std::string Config(const std::string& name, const std::string& text) {
        const fs::path path = dir_ / name;
        std::ofstream(path) << text;
        return path.string();
    }
    static Output Run(const std::string& args) {
        const char* bin = std::getenv("CORAL_BIN_DIR");
        const std::string err = (dir_ / "stderr.txt").string();
        const std::string command =
            std::string(bin ? bin : ".") + "/coral-server " + args + " 2>" + err;
        Output o;
        FILE* p = popen(command.c_str(), "r");
        if (!p) return {-1, "", "popen failed"};
        std::array<char, 512> buf;
        while (fgets(buf.data(), buf.size(), p)) o.out += buf.data();
        const int status = pclose(p);
        o.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        std::ifstream in(err);
        o.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        return o;
    }

    static fs::path dir_;
    static std::string model_;
    static ModelInfo info_;
};

fs::path CheckConfig::dir_;
std::string CheckConfig::model_;
ModelInfo CheckConfig::info_;

TEST_F(CheckConfig, AValidConfigPrintsEveryKeyResolvedAndExitsZero) {
    const std::string config =
        Config("ok.yaml", "model: " + model_ + "\nmap: " + (dir_ / "a.map").string() +
                              "\nqueue: {capacity: 12}\n");
    const Output o = Run("--config " + config + " --check-config");
    ASSERT_EQ(o.rc, 0) << o.out << o.err;
    // Set in the file, a default, a command-line-free resolved value and the checks.
    for (const std::string& text :
         {std::string("capacity: 12"), std::string("admission: true"),
          std::string("max_robots: 16"), std::string("transport: shm+udp"),
          std::string("rows: 32"),  // the tiny model's elevation image, not the default 80
          std::string("3 places"), "fingerprint " + info_.fingerprint + " matches the model",
          std::string("32-D")}) {
        EXPECT_NE(o.out.find(text), std::string::npos) << text << "\n" << o.out;
    }
    // The output is a config the server reads back.
    auto back = server::LoadServerConfig(Config("back.yaml", o.out));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->queue.capacity, 12);
    EXPECT_EQ(back->elevation.image.rows, 32);
}

TEST_F(CheckConfig, CommandLineOverridesAreResolvedToo) {
    const std::string config = Config("plain.yaml", "model: " + model_ + "\n");
    const Output o = Run("--config " + config + " --domain 42 --log-level debug --check-config");
    ASSERT_EQ(o.rc, 0) << o.out << o.err;
    EXPECT_NE(o.out.find("domain: 42"), std::string::npos) << o.out;
    EXPECT_NE(o.out.find("log_level: debug"), std::string::npos) << o.out;
    EXPECT_NE(o.out.find("map: none at start-up"), std::string::npos) << o.out;
}

TEST_F(CheckConfig, ABadConfigExitsNonZeroNamingTheKey) {
    struct Case {
        std::string text;
        std::string named;
    };
    const std::string model = "model: " + model_ + "\n";
    for (const Case& c :
         {Case{model + "queue: {max_batch: 0}\n", "queue.max_batch"},
          Case{model + "queue: {workers: 2}\n", "queue.workers"},
          Case{model + "queue: {admission: maybe}\n", "queue.admission"},
          Case{model + "dds: {transport: tcp}\n", "dds.transport"},
          Case{"model: " + (dir_ / "missing.coral").string() + "\n", "missing.coral"},
          Case{model + "map: " + (dir_ / "other.map").string() + "\n",
               "was built with model 0123456789abcdef"}}) {
        SCOPED_TRACE(c.text);
        const Output o = Run("--config " + Config("bad.yaml", c.text) + " --check-config");
        EXPECT_NE(o.rc, 0) << o.out;
        EXPECT_NE(o.err.find(c.named), std::string::npos) << o.err;
        EXPECT_EQ(o.out.find("server_id:"), std::string::npos) << "printed a config: " << o.out;
    }
}

}  // namespace
}  // namespace coral
