// Map benchmark at scale: a synthetic reference map of N places written as a real map file
// (route-like 256-D descriptors, poses, names and a geometry blob per place), its index built and
// saved beside it, then what the server's LOAD does before its swap (LoadPlaceMap +
// LoadOrBuildIndex, server/MapManager.cpp), timed on the wall clock with the file in the page
// cache; resident memory per place of the loaded map and index; top-1 query time (thread CPU)
// and agreement with exact search; then what one MAP_ADD_CURRENT costs on that map (the next
// version's places and index, sharing the old ones as server/MapManager.cpp does) against a full
// copy of the places (what every add cost before versions shared them).
//   bench_map [--places 10000,100000,1000000] [--queries 500] [--geometry-bytes 2048]
//             [--index ivf|kmeans|kdtree|linear] [--probes 8] [--lists 0] [--ivf-cells fp32|bf16]
//             [--checks 512]
//             [--dir /tmp] [--fingerprint F --keep] [--map REAL.map --query-map QUERIES.map]
// --fingerprint writes maps a server running the model with that fingerprint accepts (coral
// model-info prints it), and --keep leaves them in --dir, so that the same maps can be LOADed by
// a real coral-server (its log prints the load time).
// --map takes the places (real descriptors and geometry) from a map `coral build-map` wrote (or
// from several, comma-separated, in that order: a city map built district by district, the same
// model), the first N of them for each size (at most the map's count; default: all), and
// --query-map the
// query descriptors from another run's map (--queries of them, evenly spaced), so that the same
// figures hold for the network's descriptors and not only for the synthetic route.
#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/map/PlaceStore.hpp"
#include "common/map/SyntheticRoute.hpp"
#include "common/net/SgemmRate.hpp"

namespace {

double WallNow() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}
double CpuNow() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
double ResidentMb() {
    std::ifstream in("/proc/self/statm");
    long pages = 0, resident = 0;
    in >> pages >> resident;
    return resident * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1 << 20);
}

coral::PlaceMap MakeMap(const std::vector<coral::Descriptor>& descriptors, size_t geometry_bytes,
                        const std::string& fingerprint) {
    coral::PlaceMap map;
    map.descriptor_dim = 256;
    map.model_fingerprint = fingerprint;
    map.geometry_window = {80, 80, 0.5, false, -2.0, 8.0, coral::GeometrySampling::kMean};
    std::mt19937 rng(3);
    map.places.resize(descriptors.size());
    for (size_t i = 0; i < descriptors.size(); ++i) {
        coral::Place& p = map.places[i];
        p.descriptor = descriptors[i];
        p.T_world_lidar.translation() = Eigen::Vector3d(2.0 * i, 0, 0);
        p.run = "run-" + std::to_string(i / 10000);
        p.frame = static_cast<int>(i % 10000);
        p.stamp = static_cast<int64_t>(i) * 100000000;
        p.condition = "overcast";
        p.geometry.resize(geometry_bytes);
        for (auto& b : p.geometry) b = static_cast<uint8_t>(rng());
    }
    return map;
}

// The first n places of a real map, as the map file of that size.
coral::PlaceMap Prefix(const coral::PlaceMap& real, size_t n) {
    coral::PlaceMap map;
    map.descriptor_dim = real.descriptor_dim;
    map.model_fingerprint = real.model_fingerprint;
    map.geometry_window = real.geometry_window;
    map.places.assign(real.places.begin(), real.places.begin() + n);
    return map;
}

// "a,b,c" -> {"a", "b", "c"} (--places, --map).
std::vector<std::string> CommaList(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream ss(text);
    for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
    return out;
}

// Up to n descriptors of a map's places, evenly spaced along it.
std::vector<coral::Descriptor> EvenlySpaced(const coral::PlaceMap& map, size_t n) {
    std::vector<coral::Descriptor> out;
    const size_t count = std::min(n, map.places.size());
    for (size_t i = 0; i < count; ++i)
        out.push_back(map.places[i * map.places.size() / count].descriptor);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    std::printf("%s\n", coral::net::SgemmLine(coral::net::MeasureSgemm(1)).c_str());
    std::vector<size_t> sizes = {10000, 100000};
    size_t num_queries = 500, geometry_bytes = 2048;
    std::string dir = "/tmp", fingerprint = "bench", real_path, query_path;
    bool keep = false, sizes_given = false;
    coral::IndexConfig config;
    config.kind = "ivf";
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has_value = i + 1 < argc;
        if (a == "--places" && has_value) {
            sizes_given = true;
            sizes.clear();
            for (const std::string& item : CommaList(argv[++i])) sizes.push_back(std::stoul(item));
        } else if (a == "--queries" && has_value) {
            num_queries = std::stoul(argv[++i]);
        } else if (a == "--geometry-bytes" && has_value) {
            geometry_bytes = std::stoul(argv[++i]);
        } else if (a == "--index" && has_value) {
            config.kind = argv[++i];
        } else if (a == "--probes" && has_value) {
            config.ivf_probes = std::atoi(argv[++i]);
        } else if (a == "--ivf-cells" && has_value) {
            config.ivf_cells = argv[++i];
        } else if (a == "--lists" && has_value) {
            config.ivf_lists = std::atoi(argv[++i]);
        } else if (a == "--checks" && has_value) {
            config.checks = std::atoi(argv[++i]);
        } else if (a == "--dir" && has_value) {
            dir = argv[++i];
        } else if (a == "--fingerprint" && has_value) {
            fingerprint = argv[++i];
        } else if (a == "--map" && has_value) {
            real_path = argv[++i];
        } else if (a == "--query-map" && has_value) {
            query_path = argv[++i];
        } else if (a == "--keep") {
            keep = true;
        } else {
            std::fprintf(stderr,
                         "usage: %s [--places N,N,...] [--queries Q] [--geometry-bytes B] "
                         "[--index ivf|kmeans|kdtree|linear] [--probes P] [--lists L] "
                         "[--ivf-cells fp32|bf16] [--checks C] [--dir DIR] [--fingerprint F] "
                         "[--keep] "
                         "[--map REAL.map --query-map QUERIES.map]\n",
                         argv[0]);
            return 2;
        }
    }
    if (coral::Status s = config.Validate(); !s.ok()) {
        std::fprintf(stderr, "%s\n", s.ToString().c_str());
        return 2;
    }
    if (real_path.empty() != query_path.empty()) {
        std::fprintf(stderr, "--map and --query-map go together\n");
        return 2;
    }
    std::optional<coral::PlaceMap> real;
    std::vector<coral::Descriptor> real_queries;
    if (!real_path.empty()) {
        const std::vector<std::string> parts = CommaList(real_path);
        auto loaded = coral::LoadPlaceMap(parts.front());
        auto queries = coral::LoadPlaceMap(query_path, loaded.ok() ? loaded->descriptor_dim : 0);
        for (const auto* r : {&loaded, &queries}) {
            if (!r->ok()) {
                std::fprintf(stderr, "%s\n", r->status().ToString().c_str());
                return 1;
            }
        }
        for (size_t k = 1; k < parts.size(); ++k) {
            auto more = coral::LoadPlaceMap(parts[k], loaded->descriptor_dim);
            if (!more.ok()) {
                std::fprintf(stderr, "%s\n", more.status().ToString().c_str());
                return 1;
            }
            if (more->model_fingerprint != loaded->model_fingerprint) {
                std::fprintf(stderr, "%s: model %s, %s has model %s\n", parts[k].c_str(),
                             more->model_fingerprint.c_str(), parts[0].c_str(),
                             loaded->model_fingerprint.c_str());
                return 2;
            }
            // One map file holds one geometry window for all its places.
            if (!(more->geometry_window == loaded->geometry_window)) {
                std::fprintf(stderr, "%s: its geometry window differs from %s's\n",
                             parts[k].c_str(), parts[0].c_str());
                return 2;
            }
            loaded->places.insert(loaded->places.end(),
                                  std::make_move_iterator(more->places.begin()),
                                  std::make_move_iterator(more->places.end()));
        }
        real = std::move(loaded).value();
        real_queries = EvenlySpaced(*queries, num_queries);
        if (!sizes_given) sizes = {real->places.size()};
        for (size_t n : sizes) {
            if (n == 0 || n > real->places.size()) {
                std::fprintf(stderr, "--places %zu: %s holds %zu places\n", n, real_path.c_str(),
                             real->places.size());
                return 2;
            }
        }
        std::printf(
            "real descriptors: %zu places of %zu map(s) %s (%d-D, model %s), %zu "
            "queries from %s\n",
            real->places.size(), parts.size(), real_path.c_str(), real->descriptor_dim,
            real->model_fingerprint.c_str(), real_queries.size(), query_path.c_str());
    }
    const int dim = real ? real->descriptor_dim : 256;
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    const std::string geometry =
        real ? "each real place's own geometry"
             : std::to_string(geometry_bytes) + " bytes of geometry per place";
    std::printf(
        "index %s (probes %d, lists %d, cells %s, checks %d), %s, %zu queries, %d-D; load = wall "
        "time, query = thread CPU; GLIBC_TUNABLES=%s\n",
        config.kind.c_str(), config.ivf_probes, config.ivf_lists, config.ivf_cells.c_str(),
        config.checks, geometry.c_str(), real ? real_queries.size() : num_queries, dim,
        tunables ? tunables : "(unset)");
    std::printf("%-8s %8s %9s %9s %9s %10s %9s %10s %9s %10s %10s %8s %9s\n", "places", "save_s",
                "map_MB", "build_s", "index_MB", "load_map_s", "index_s", "to_swap_s", "KB/place",
                "query_ms", "top1_agree", "add_ms", "copy_ms");
    coral::SyntheticRouteConfig route;
    for (size_t n : sizes) {
        const std::string path =
            dir + "/bench_map_" + (keep ? std::to_string(n) : std::to_string(::getpid())) + ".map";
        std::vector<coral::Descriptor> descriptors, queries;
        if (real) {
            for (size_t i = 0; i < n; ++i) descriptors.push_back(real->places[i].descriptor);
            queries = real_queries;
        } else {
            descriptors = coral::MakeRouteDescriptors(n, route);
            queries = coral::MakeNoisyQueries(descriptors, num_queries, route);
        }
        double save_s = 0, build_s = 0;
        {
            const coral::PlaceMap map =
                real ? Prefix(*real, n) : MakeMap(descriptors, geometry_bytes, fingerprint);
            double t = WallNow();
            if (coral::Status s = coral::SavePlaceMap(map, path); !s.ok()) {
                std::fprintf(stderr, "%s\n", s.ToString().c_str());
                return 1;
            }
            save_s = WallNow() - t;
            t = WallNow();
            coral::PlaceIndex index(config);
            if (coral::Status s = index.Build(map); !s.ok()) {
                std::fprintf(stderr, "%s\n", s.ToString().c_str());
                return 1;
            }
            build_s = WallNow() - t;
            if (coral::Status s = index.Save(coral::IndexPathFor(path)); !s.ok()) {
                std::fprintf(stderr, "%s\n", s.ToString().c_str());
                return 1;
            }
        }
        std::error_code ec;
        const double map_mb = std::filesystem::file_size(path, ec) / 1048576.0;
        const double index_mb =
            std::filesystem::exists(coral::IndexPathFor(path))
                ? std::filesystem::file_size(coral::IndexPathFor(path), ec) / 1048576.0
                : 0.0;

        // What MapManager::Load runs before it swaps the map in. The memory the map above was
        // built in goes back to the system first, so that the growth is the loaded map's.
        malloc_trim(0);
        const double rss0 = ResidentMb();
        double t = WallNow();
        auto map = coral::LoadPlaceMap(path, dim);
        const double load_map_s = WallNow() - t;
        if (!map.ok()) {
            std::fprintf(stderr, "%s\n", map.status().ToString().c_str());
            return 1;
        }
        const double t_index = WallNow();
        auto index = coral::LoadOrBuildIndex(*map, path, config, false);
        const double index_s = WallNow() - t_index, to_swap_s = WallNow() - t;
        if (!index.ok()) {
            std::fprintf(stderr, "%s\n", index.status().ToString().c_str());
            return 1;
        }
        const double kb_per_place = (ResidentMb() - rss0) * 1024.0 / n;

        std::vector<int> truth(queries.size());
        {
            coral::IndexConfig lin;
            lin.kind = "linear";
            coral::PlaceIndex exact(lin);
            exact.Build(descriptors, dim);
            const auto found = exact.QueryBatch(queries, 1);
            for (size_t q = 0; q < queries.size(); ++q) truth[q] = found[q].at(0).place;
        }
        size_t agree = 0;
        t = CpuNow();
        for (size_t q = 0; q < queries.size(); ++q) {
            const auto m = index->Query(queries[q], 1);
            agree += !m.empty() && m[0].place == truth[q];
        }
        const double query_ms = (CpuNow() - t) * 1e3 / queries.size();
        const std::string kind = index->kind();

        // MAP_ADD_CURRENT, kAdds times (server/MapManager.cpp AddPlace): the next version's
        // places and index made from the current ones, which stay whole until it replaces them.
        constexpr int kAdds = 20;
        coral::PlaceStore store(std::move(map->places));
        coral::PlaceIndex current = std::move(index).value();
        t = WallNow();
        for (int a = 0; a < kAdds; ++a) {
            coral::Place place = store[static_cast<size_t>(a) * n / kAdds];
            place.frame = -1 - a;
            coral::PlaceStore next = store.Appended(std::move(place));
            auto grown = current.Copy();
            const coral::Status added =
                grown.ok() ? grown->Add({next[next.size() - 1].descriptor}) : grown.status();
            if (!added.ok()) {
                std::fprintf(stderr, "%s\n", added.ToString().c_str());
                return 1;
            }
            store = std::move(next);
            current = std::move(grown).value();
        }
        const double add_ms = (WallNow() - t) * 1e3 / kAdds;
        t = WallNow();
        if (store.Copy().size() != n + kAdds) return 1;
        const double copy_ms = (WallNow() - t) * 1e3;
        std::printf(
            "%-8zu %8.2f %9.1f %9.2f %9.2f %10.2f %9.2f %10.2f %9.2f %10.3f %10.4f %8.3f %9.1f  "
            "(%s)\n",
            n, save_s, map_mb, build_s, index_mb, load_map_s, index_s, to_swap_s, kb_per_place,
            query_ms, double(agree) / queries.size(), add_ms, copy_ms, kind.c_str());
        std::fflush(stdout);
        if (keep) {
            std::printf("kept %s and %s\n", path.c_str(), coral::IndexPathFor(path).c_str());
            continue;
        }
        std::filesystem::remove(path, ec);
        std::filesystem::remove(coral::IndexPathFor(path), ec);
    }
    return 0;
}
