// The server and two robots in separate network namespaces joined by veth pairs and a bridge,
// DDS over UDP only (each side lists its own address and loopback, discovery through initial
// peers in case multicast does not cross the bridge): both robots are answered. DDS domain 65.
// Skipped where network namespaces cannot be made (no root / CAP_NET_ADMIN, no iproute2).
#include <nlohmann/json.hpp>

#include "tests/integration/ServiceFixture.hpp"

namespace coral::testing {
namespace {

constexpr int kDomain = 65;

// Names and a 10.x.y.0/24 subnet unique to this process, so parallel runs do not collide.
struct Netns {
    std::string tag;
    std::string subnet;
    std::vector<std::string> names;
    bool bridge = false;

    Netns() {
        const int id = ::getpid() % 60000;
        tag = "cr" + std::to_string(id);
        subnet = "10." + std::to_string(100 + id / 250) + "." + std::to_string(id % 250) + ".";
    }
    std::string Address(int i) const { return subnet + std::to_string(i + 1); }
    std::string Name(int i) const { return tag + "n" + std::to_string(i); }

    // Builds namespace i with veth <tag>v<i> on the bridge; false (and a reason) on failure.
    bool Add(int i, std::string& why) {
        const std::string ns = Name(i), veth = tag + "v" + std::to_string(i),
                          peer = tag + "p" + std::to_string(i);
        const std::string cmds[] = {
            "ip netns add " + ns,
            "ip link add " + veth + " type veth peer name " + peer,
            "ip link set " + peer + " netns " + ns,
            "ip link set " + veth + " master " + tag + "br",
            "ip link set " + veth + " up",
            "ip netns exec " + ns + " ip addr add " + Address(i) + "/24 dev " + peer,
            "ip netns exec " + ns + " ip link set " + peer + " up",
            "ip netns exec " + ns + " ip link set lo up",
        };
        names.push_back(ns);
        for (const auto& c : cmds) {
            if (Shell(c + " > /dev/null 2>&1") != 0) {
                why = "'" + c + "' failed";
                return false;
            }
        }
        return true;
    }
    bool Setup(int count, std::string& why) {
        if (Shell("ip link add " + tag + "br type bridge > /dev/null 2>&1") != 0) {
            why = "cannot create a bridge (needs root or CAP_NET_ADMIN)";
            return false;
        }
        bridge = true;
        if (Shell("ip link set " + tag + "br up > /dev/null 2>&1") != 0) {
            why = "cannot bring the bridge up";
            return false;
        }
        for (int i = 0; i < count; ++i) {
            if (!Add(i, why)) return false;
        }
        return true;
    }
    ~Netns() {
        for (const auto& ns : names) Shell("ip netns delete " + ns + " > /dev/null 2>&1");
        if (bridge) Shell("ip link delete " + tag + "br > /dev/null 2>&1");
        for (size_t i = 0; i < names.size(); ++i)
            Shell("ip link delete " + tag + "v" + std::to_string(i) + " > /dev/null 2>&1");
    }
};

TEST(MultiHost, ServerAndTwoRobotsInSeparateNamespacesOverUdp) {
    if (Shell("command -v ip > /dev/null 2>&1") != 0)
        GTEST_SKIP() << "iproute2 (ip) is not installed";
    Netns net;
    std::string why;
    {
        // Probe first so that a machine without the permission skips instead of failing.
        if (Shell("ip netns add " + net.tag + "probe > /dev/null 2>&1") != 0) {
            GTEST_SKIP()
                << "network namespaces are not permitted here (ip netns add failed: needs root or "
                   "CAP_SYS_ADMIN + CAP_NET_ADMIN)";
        }
        Shell("ip netns delete " + net.tag + "probe > /dev/null 2>&1");
    }
    if (!net.Setup(3, why)) GTEST_SKIP() << "cannot build the test network: " << why;

    auto data = ServiceData::Make("multihost");
    ASSERT_TRUE(data);
    const std::string server_ip = net.Address(0);
    const fs::path config = data->dir / "server_udp.yaml";
    std::ofstream(config) << "server_id: multihost-server\n"
                          << "dds: {domain: " << kDomain << ", topic_prefix: " << TestPrefix()
                          << ", transport: udp, udp_interfaces: [" << server_ip
                          << ", 127.0.0.1], initial_peers: [" << net.Address(1) << ", "
                          << net.Address(2) << "]}\n"
                          << "model: " << data->model.string() << "\n"
                          << "map: " << data->map_a.string() << "\n"
                          << "allowed_map_dirs: [" << data->maps_dir.string() << "]\n"
                          << "index: {kind: linear}\n";
    ServerProcess server(config, data->dir / "server.log", net.Name(0));

    // Each robot: coral-client query inside its namespace, publishing frames first.
    std::vector<std::thread> robots;
    std::vector<std::string> outputs(2);
    std::vector<int> codes(2, -1);
    for (int i = 0; i < 2; ++i) {
        robots.emplace_back([&, i] {
            const fs::path out = data->dir / ("robot" + std::to_string(i) + ".json");
            const std::string cmd =
                "ip netns exec " + net.Name(i + 1) + " " + BinDir() + "/coral-client query --json" +
                " --domain " + std::to_string(kDomain) + " --prefix " + TestPrefix() +
                " --transport udp --interface " + net.Address(i + 1) +
                " --interface 127.0.0.1 --peer " + server_ip +
                " --discovery-ms 30000 --timeout-ms 20000 --ground-truth-poses --robot ns-robot" +
                std::to_string(i) + " --dataset " + data->dataset.string() + " --run " +
                data->RunAt(i + 1).name + " --frame " + std::to_string(data->frames - 1) +
                " --accumulate " + std::to_string(data->frames) + " > " + out.string() + " 2> " +
                out.string() + ".err";
            codes[i] = Shell(cmd);
            std::ifstream in(out);
            outputs[i].assign(std::istreambuf_iterator<char>(in), {});
        });
    }
    for (auto& t : robots) t.join();
    for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(codes[i], 0) << "robot " << i << " output: " << outputs[i];
        auto j = nlohmann::json::parse(outputs[i], nullptr, false);
        ASSERT_FALSE(j.is_discarded()) << outputs[i];
        EXPECT_EQ(j.value("status", ""), "OK") << outputs[i];
        EXPECT_TRUE(j.value("replied", false));
        EXPECT_EQ(j["matches"].size(), 5u);
        // The answer equals the offline path's for that robot's frames.
        auto offline =
            data->OfflineMatches(data->RunAt(i + 1), data->frames - 1, 1000, data->map_a);
        ASSERT_TRUE(offline.ok());
        RecognizeResult r;
        r.status = Status::Ok();
        for (const auto& m : j["matches"]) {
            PlaceMatchResult p;
            p.place_id = m["place_id"].get<int>();
            p.distance = m["distance"].get<float>();
            r.matches.push_back(p);
        }
        ExpectSameRanking(r, *offline, 5, "robot " + std::to_string(i));
    }
    EXPECT_EQ(server.Kill(SIGINT), 0) << server.Tail();
}

}  // namespace
}  // namespace coral::testing
