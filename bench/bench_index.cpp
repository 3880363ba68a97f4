// Place index benchmark: build time, query time and top-1 agreement with exact search for
// linear / inverted-file / kd-forest / k-means indexes on route-like synthetic descriptor maps
// (1 thread).
// Times are thread CPU seconds (robust on a shared machine; wall time is higher under load).
//   bench_index [--sizes 10000,100000] [--queries 1000] [--sweep] [--step 0.02] [--noise 0.01]
//               [--ivf lists:probes,...]   (only these inverted files)
// --sweep also tries other k-means branchings / iterations and check counts.
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "common/map/PlaceIndex.hpp"
#include "common/map/SyntheticRoute.hpp"
#include "common/net/SgemmRate.hpp"

namespace {

// CPU time of this thread: the machine is shared, and wall time would measure the neighbours.
struct Clock {
    using time_point = double;
    static double now() {
        timespec ts{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
        return ts.tv_sec + 1e-9 * ts.tv_nsec;
    }
};
double Seconds(double a) { return Clock::now() - a; }

struct Variant {
    std::string label;
    coral::IndexConfig config;
};

// --ivf lists:probes,...: only these inverted files (lists 0 = sqrt(places)).
std::vector<Variant> IvfVariants(const std::string& list) {
    std::vector<Variant> v;
    std::stringstream items(list);
    for (std::string item; std::getline(items, item, ',');) {
        int lists = 0, probes = 0;
        if (std::sscanf(item.c_str(), "%d:%d", &lists, &probes) != 2) continue;
        coral::IndexConfig c;
        c.kind = "ivf";
        c.ivf_lists = lists;
        c.ivf_probes = probes;
        v.push_back({"ivf " + (lists > 0 ? std::to_string(lists) : std::string("sqrt(n)")) +
                         " cells, " + std::to_string(probes) + " probes",
                     c});
    }
    return v;
}

std::vector<Variant> Variants(bool sweep, const std::string& kmeans_list) {
    std::vector<Variant> v;
    auto add = [&v](std::string label, std::string kind, int branching, int iterations, int trees,
                    int checks) {
        coral::IndexConfig c;
        c.kind = kind;
        c.kmeans_branching = branching;
        c.kmeans_iterations = iterations;
        c.kdtree_trees = trees;
        c.checks = checks;
        v.push_back({label, c});
    };
    for (int probes : {4, 8, 16}) {
        coral::IndexConfig c;
        c.kind = "ivf";
        c.ivf_probes = probes;
        v.push_back({"ivf sqrt(n) cells, " + std::to_string(probes) + " probes", c});
    }
    add("kdtree t8 c1024", "kdtree", 32, 11, 8, 1024);
    add("kdtree t8 c4096", "kdtree", 32, 11, 8, 4096);
    add("kmeans b32 i11 c1024 (FACTS 9)", "kmeans", 32, 11, 8, 1024);
    const coral::IndexConfig defaults;
    add("kmeans default b" + std::to_string(defaults.kmeans_branching) + " i" +
            std::to_string(defaults.kmeans_iterations) + " c" + std::to_string(defaults.checks),
        "kmeans", defaults.kmeans_branching, defaults.kmeans_iterations, 8, defaults.checks);
    add("kmeans b64 i3 c512", "kmeans", 64, 3, 8, 512);
    // --kmeans b:i:c,b:i:c,...: only these k-means variants (after the default ones).
    std::stringstream list(kmeans_list);
    for (std::string item; std::getline(list, item, ',');) {
        int b = 0, it = 0, c = 0;
        if (std::sscanf(item.c_str(), "%d:%d:%d", &b, &it, &c) == 3)
            add("kmeans b" + std::to_string(b) + " i" + std::to_string(it) + " c" +
                    std::to_string(c),
                "kmeans", b, it, 8, c);
    }
    if (sweep) {
        for (int b : {16, 32, 64})
            for (int it : {1, 5})
                for (int c : {128, 256, 512})
                    add("kmeans b" + std::to_string(b) + " i" + std::to_string(it) + " c" +
                            std::to_string(c),
                        "kmeans", b, it, 8, c);
    }
    return v;
}

}  // namespace

int main(int argc, char** argv) {
    // The machine's reference rate, so that the figures below are also ratios (bench/README.md).
    std::printf("%s\n", coral::net::SgemmLine(coral::net::MeasureSgemm(1)).c_str());
    std::vector<size_t> sizes = {10000, 100000};
    size_t num_queries = 1000;
    bool sweep = false;
    std::string kmeans_list, ivf_list;
    coral::SyntheticRouteConfig route;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has_value = i + 1 < argc;
        if (a == "--sizes" && has_value) {
            sizes.clear();
            std::stringstream ss(argv[++i]);
            std::string item;
            while (std::getline(ss, item, ',')) sizes.push_back(std::stoul(item));
        } else if (a == "--queries" && has_value) {
            num_queries = std::stoul(argv[++i]);
        } else if (a == "--step" && has_value) {
            route.step_per_dim = std::atof(argv[++i]);
        } else if (a == "--noise" && has_value) {
            route.query_noise_per_dim = std::atof(argv[++i]);
        } else if (a == "--kmeans" && has_value) {
            kmeans_list = argv[++i];
        } else if (a == "--ivf" && has_value) {
            ivf_list = argv[++i];
        } else if (a == "--sweep") {
            sweep = true;
        } else {
            std::fprintf(stderr,
                         "usage: %s [--sizes N,N,...] [--queries Q] [--sweep] [--kmeans b:i:c,...] "
                         "[--ivf lists:probes,...] [--step S] [--noise S]\n",
                         argv[0]);
            return 2;
        }
    }
    std::printf("route step %.3f/dim, query noise %.3f/dim, %zu queries, 256-D, 1 thread\n",
                route.step_per_dim, route.query_noise_per_dim, num_queries);
    std::printf("%-9s %-32s %10s %12s %10s %10s %10s\n", "places", "index", "build_s", "query_ms",
                "top1_agree", "save_s", "load_s");
    for (size_t n : sizes) {
        const auto places = coral::MakeRouteDescriptors(n, route);
        const auto queries = coral::MakeNoisyQueries(places, num_queries, route);
        coral::IndexConfig lin;
        lin.kind = "linear";
        coral::PlaceIndex exact(lin);
        auto t0 = Clock::now();
        exact.Build(places, route.dim);
        const double lin_build = Seconds(t0);
        std::vector<int> truth(queries.size());
        t0 = Clock::now();
        for (size_t q = 0; q < queries.size(); ++q)
            truth[q] = exact.Query(queries[q], 1).at(0).place;
        const double lin_query = Seconds(t0) * 1e3 / queries.size();
        std::printf("%-9zu %-32s %10.2f %12.3f %10.4f %10s %10s\n", n, "linear (exact)", lin_build,
                    lin_query, 1.0, "-", "-");
        std::fflush(stdout);
        for (const Variant& v :
             ivf_list.empty() ? Variants(sweep, kmeans_list) : IvfVariants(ivf_list)) {
            coral::PlaceIndex index(v.config);
            t0 = Clock::now();
            const coral::Status s = index.Build(places, route.dim);
            const double build = Seconds(t0);
            if (!s.ok()) {
                std::printf("%-9zu %-32s build failed: %s\n", n, v.label.c_str(),
                            s.ToString().c_str());
                continue;
            }
            size_t agree = 0;
            t0 = Clock::now();
            for (size_t q = 0; q < queries.size(); ++q) {
                const auto m = index.Query(queries[q], 1);
                agree += !m.empty() && m[0].place == truth[q];
            }
            const double query = Seconds(t0) * 1e3 / queries.size();
            const std::string file = "/tmp/bench_index_" + std::to_string(::getpid()) + ".index";
            t0 = Clock::now();
            const bool saved = index.Save(file).ok();
            const double save = Seconds(t0);
            coral::PlaceIndex loaded(v.config);
            t0 = Clock::now();
            const bool ok = saved && loaded.Load(file, places, route.dim).ok();
            const double load = Seconds(t0);
            std::remove(file.c_str());
            std::printf("%-9zu %-32s %10.2f %12.3f %10.4f %10.2f %10s\n", n, v.label.c_str(), build,
                        query, double(agree) / queries.size(), save,
                        ok ? std::to_string(load).substr(0, 5).c_str() : "FAILED");
            std::fflush(stdout);
        }
    }
    return 0;
}
