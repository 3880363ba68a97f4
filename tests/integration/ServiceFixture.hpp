#pragma once
// Shared by the process-level service tests: a tiny simulated dataset (`coral sim`), an untrained
// lite model file, map files built from one run with the same code path as `coral build-map` /
// `coral eval` (ObservationBuilder + DescriptorModel::Embed), a coral-server child process and
// the offline reference answer for a frame.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "client/Client.hpp"
#include "common/dataset/Dataset.hpp"
#include "common/eval/RunDescriptors.hpp"
#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/net/DescriptorModel.hpp"

namespace coral::testing {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline std::string BinDir() {
    const char* dir = std::getenv("CORAL_BIN_DIR");
    return dir ? dir : "";
}

// Runs a command line (sh -c), returns its exit status.
inline int Shell(const std::string& command) {
    const int rc = std::system(command.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

inline std::string TestPrefix();

// The last `lines` lines of a log file, for a failure message (a server's own log is removed with
// its test directory, so a test that sees an unclean exit prints what the server said last).
inline std::string LogTail(const fs::path& log, size_t lines = 40) {
    std::ifstream in(log);
    std::vector<std::string> tail;
    for (std::string line; std::getline(in, line);) {
        tail.push_back(std::move(line));
        if (tail.size() > lines) tail.erase(tail.begin());
    }
    std::string out = "--- last lines of " + log.string() + " ---\n";
    for (const auto& l : tail) out += l + "\n";
    return out;
}

// What a robot sends for a frame: the run's stamp shifted by 1 s (as coral-client replay does,
// so that none is 0; the elevation map only uses stamp differences) and the ground-truth pose.
inline TimestampNs SentStamp(const Frame& f) { return f.stamp + 1000000000LL; }

// Frames 0..last of a run through a client as robot `robot`: what DescribeRun fuses offline.
inline Status PublishFrames(Client& client, const Dataset& data, const std::string& robot,
                            const std::string& run, int last) {
    for (int i = 0; i <= last; ++i) {
        auto frame = data.Load(run, i, kFrameAll);
        if (!frame.ok()) return frame.status();
        if (Status s = client.PublishCamera(robot, frame->image, frame->intrinsics,
                                            frame->T_lidar_camera, SentStamp(*frame));
            !s.ok())
            return s;
        if (Status s =
                client.PublishScan(robot, frame->cloud, frame->T_world_lidar, SentStamp(*frame));
            !s.ok())
            return s;
    }
    return Status::Ok();
}

// Dataset, model and maps in a temp dir, made once per test file.
struct ServiceData {
    fs::path dir;
    fs::path dataset, model, map_a, map_b, maps_dir;
    std::shared_ptr<Dataset> data;
    std::shared_ptr<DescriptorModel> net;
    int frames = 16;

    const RunInfo& RunAt(size_t i) const { return data->runs().at(i); }

    // The descriptors `coral build-map` / `coral eval` compute (common/eval RunDescriptors).
    Result<std::vector<DescribedFrame>> Describe(const RunInfo& run,
                                                 const FrameSelection& sel) const {
        DescribeOptions options;
        options.selection = sel;
        return DescribeRun(*data, run, *net, options, nullptr);
    }

    Status BuildMap(const RunInfo& run, double every_m, const fs::path& out) const {
        FrameSelection sel;
        sel.every_m = every_m;
        auto described = Describe(run, sel);
        if (!described.ok()) return described.status();
        PlaceMap map;
        map.descriptor_dim = net->info().descriptor_dim;
        map.model_fingerprint = net->info().fingerprint;
        AppendPlaces(map, run, std::move(described).value());
        return SavePlaceMap(map, out.string());
    }

    static std::unique_ptr<ServiceData> Make(const std::string& name) {
        auto s = std::make_unique<ServiceData>();
        s->dir = fs::temp_directory_path() / ("coral_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(s->dir);
        s->maps_dir = s->dir / "maps";
        fs::create_directories(s->maps_dir);
        s->dataset = s->dir / "data";
        const std::string sim = BinDir() + "/coral sim --small --out " + s->dataset.string() +
                                " --seed 5 --frames " + std::to_string(s->frames) +
                                " --conditions overcast,night,snow > " +
                                (s->dir / "sim.log").string() + " 2>&1";
        EXPECT_EQ(Shell(sim), 0) << sim;
        auto data = Dataset::Open(s->dataset.string());
        EXPECT_TRUE(data.ok()) << data.status().ToString();
        if (!data.ok()) return nullptr;
        s->data = *data;
        EXPECT_GE(s->data->runs().size(), 3u);
        if (s->data->runs().size() < 3) return nullptr;
        auto net = DescriptorModel::CreateUntrained("lite", 3);
        EXPECT_TRUE(net.ok()) << net.status().ToString();
        if (!net.ok()) return nullptr;
        s->model = s->dir / "model.pt";
        EXPECT_TRUE((*net)->Save(s->model.string()).ok());
        auto loaded = DescriptorModel::Load(s->model.string());  // what the server will run
        EXPECT_TRUE(loaded.ok()) << loaded.status().ToString();
        if (!loaded.ok()) return nullptr;
        s->net = *loaded;
        s->map_a = s->maps_dir / "a.map";
        s->map_b = s->maps_dir / "b.map";
        EXPECT_TRUE(s->BuildMap(s->RunAt(0), 1.0, s->map_a).ok());
        EXPECT_TRUE(s->BuildMap(s->RunAt(1), 3.0, s->map_b).ok());
        return s;
    }

    ~ServiceData() {
        if (!dir.empty()) fs::remove_all(dir);
    }

    // A server config for domain `domain` (loopback UDP + SHM), written to the temp dir.
    fs::path WriteConfig(int domain, const std::string& extra = "") const {
        const fs::path path = dir / ("server_" + std::to_string(domain) + ".yaml");
        std::ofstream(path) << "server_id: test-server\n"
                            << "dds: {domain: " << domain << ", topic_prefix: " << TestPrefix()
                            << ", udp_interfaces: [127.0.0.1]}\n"
                            << "model: " << model.string() << "\n"
                            << "map: " << map_a.string() << "\n"
                            << "allowed_map_dirs: [" << maps_dir.string() << "]\n"
                            << "index: {kind: linear}\n"
                            << "sessions: {timeout_s: 600}\n"
                            << "log_level: info\n"
                            << extra;
        return path;
    }

    // Top-k of the offline path for frame `last` of a run (every scan 0..last fused, the
    // camera frame of `last`): the reference a server reply must equal.
    Result<std::vector<Match>> OfflineMatches(const RunInfo& run, int last, int k,
                                              const fs::path& map_file) const {
        FrameSelection sel;
        sel.first_frame = last;
        sel.every_m = 1e9;  // keeps exactly `last`
        auto described = Describe(run, sel);
        if (!described.ok()) return described.status();
        if (described->size() != 1 || described->front().frame != last) {
            return Status::Internal("offline path did not describe frame " + std::to_string(last));
        }
        auto map = LoadPlaceMap(map_file.string());
        if (!map.ok()) return map.status();
        IndexConfig ic;
        ic.kind = "linear";
        PlaceIndex index(ic);
        std::vector<Descriptor> descriptors;
        for (const auto& p : map->places) descriptors.push_back(p.descriptor);
        if (Status s = index.Build(descriptors, map->descriptor_dim); !s.ok()) return s;
        return index.Query(described->front().descriptor, k);
    }
};

// coral-server as a child process (optionally inside a network namespace); killed on destruction.
class ServerProcess {
  public:
    ServerProcess(const fs::path& config, const fs::path& log, const std::string& netns = "")
        : log_(log) {
        pid_ = fork();
        if (pid_ == 0) {
            const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
            if (fd >= 0) {
                dup2(fd, 1);
                dup2(fd, 2);
            }
            const std::string server = BinDir() + "/coral-server";
            if (netns.empty()) {
                execl(server.c_str(), server.c_str(), "--config", config.c_str(),
                      static_cast<char*>(nullptr));
            } else {
                execlp("ip", "ip", "netns", "exec", netns.c_str(), server.c_str(), "--config",
                       config.c_str(), static_cast<char*>(nullptr));
            }
            _exit(127);
        }
    }
    ~ServerProcess() {
        if (pid_ > 0) Kill(SIGKILL);
    }
    // Sends the signal and waits for the exit; returns the exit status (-signal if killed).
    int Kill(int sig) {
        if (pid_ <= 0) return -1;
        ::kill(pid_, sig);
        int status = 0;
        waitpid(pid_, &status, 0);
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    }
    // The end of the server's log, for the message of a failed check on its exit status.
    std::string Tail() const { return "coral-server did not exit cleanly\n" + LogTail(log_); }
    // Whether it still runs and the end of its log, for a failed check while it should serve.
    std::string State() const {
        return std::string("coral-server ") + (Running() ? "runs" : "exited") + "\n" +
               LogTail(log_);
    }
    bool Running() const {
        if (pid_ <= 0) return false;
        return waitpid(pid_, nullptr, WNOHANG) == 0;
    }

  private:
    fs::path log_;
    pid_t pid_ = -1;
};

// Checks a server reply against the offline path's distances to every place (all_offline, as
// OfflineMatches with k = map size). The descriptors match up to float rounding (poses travel as
// quaternions, stamps are shifted, batches differ), and an untrained model puts places within
// ~1e-3 of each other, so ranks may swap only between places whose offline distances are tied
// within `tol`; every returned distance must equal the offline one within `tol`. Measured
// differences are 1e-4..6e-4 at distances of 0.12..0.15 since the MLP-bias initialisation fix
// spread untrained descriptors more; 2e-3 leaves margin and still separates ranks.
inline void ExpectSameRanking(const RecognizeResult& r, const std::vector<Match>& all_offline,
                              size_t k, const std::string& who, float tol = 2e-3f) {
    ASSERT_EQ(r.matches.size(), std::min(k, all_offline.size())) << who;
    std::map<int, float> offline;
    for (const Match& m : all_offline) offline[m.place] = m.distance;
    const float kth = all_offline.at(r.matches.size() - 1).distance;
    for (size_t i = 0; i < r.matches.size(); ++i) {
        const auto& m = r.matches[i];
        ASSERT_TRUE(offline.count(m.place_id)) << who << ": unknown place " << m.place_id;
        EXPECT_NEAR(m.distance, offline[m.place_id], tol) << who << " rank " << i;
        // In the offline top-k, or tied with its last entry.
        EXPECT_LE(offline[m.place_id], kth + tol)
            << who << " rank " << i << " place " << m.place_id;
        // Rank i of the offline path is this place, or one tied with it.
        EXPECT_NEAR(offline[m.place_id], all_offline[i].distance, tol) << who << " rank " << i;
    }
}

// Topic prefix unique to this test process: ctest runs each test case as its own process, in
// parallel with -j, so a domain per test file alone would let two servers see each other.
inline std::string TestPrefix() { return "coral_test_" + std::to_string(::getpid()); }

inline ClientConfig LoopbackClient(int domain) {
    ClientConfig c;
    c.domain = domain;
    c.topic_prefix = TestPrefix();
    c.transport.udp_interfaces = {"127.0.0.1"};
    return c;
}

}  // namespace coral::testing
