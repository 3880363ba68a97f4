#include "tools/sim/Tour.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "tools/sim/Random.hpp"

namespace coral::sim {
namespace {

using Vertex = std::pair<int, int>;  // (i, j) = (xs[i], ys[j])

struct Edge {
    Vertex a, b;
    bool operator<(const Edge& o) const { return std::tie(a, b) < std::tie(o.a, o.b); }
};

Edge Undirected(Vertex a, Vertex b) { return a < b ? Edge{a, b} : Edge{b, a}; }

}  // namespace

std::vector<Eigen::Vector2d> PlanTour(const Town& town, double length_m, TourStats* stats) {
    const int lo = town.inner_first, hi = town.inner_first + town.inner_cells;
    auto point = [&](Vertex v) { return Eigen::Vector2d(town.xs[v.first], town.ys[v.second]); };
    auto inside = [&](Vertex v) {
        return v.first >= lo && v.first <= hi && v.second >= lo && v.second <= hi;
    };
    // Start on the loop's first corner, heading along the loop (its nearest grid vertex).
    Vertex at{lo, lo};
    double best = 1e18;
    const Eigen::Vector2d start = town.route.empty() ? point(at) : town.route.front();
    for (int i = lo; i <= hi; ++i)
        for (int j = lo; j <= hi; ++j)
            if (double d = (point({i, j}) - start).squaredNorm(); d < best) {
                best = d;
                at = {i, j};
            }
    Rng rng(Hash(town.options.seed, 0x746f7572ull));
    std::map<Edge, std::array<int, 2>> ways;  // per street: times driven a->b (a < b), b->a
    Vertex from{-1, -1};
    std::vector<Vertex> path{at};
    double driven = 0.0;
    const int steps[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    while (driven < length_m && path.size() < 100000) {
        std::vector<std::pair<Vertex, double>> options;
        for (const auto& s : steps) {
            const Vertex next{at.first + s[0], at.second + s[1]};
            if (!inside(next) || next == from) continue;  // no U-turns
            const Edge e = Undirected(at, next);
            const auto& w_e = ways[e];
            const int same = w_e[at < next ? 0 : 1], other = w_e[at < next ? 1 : 0];
            // Least driven first; a street driven only the other way is the most wanted.
            double w = 1.0 / std::pow(1.0 + same + other, 2.0);
            if (other > 0 && same == 0) w *= 4.0;
            options.emplace_back(next, w);
        }
        if (options.empty()) break;  // cannot happen on a grid of at least 2x2 cells
        double total = 0.0;
        for (const auto& o : options) total += o.second;
        double pick = rng.Uniform(0.0, total);
        Vertex next = options.back().first;
        for (const auto& o : options) {
            if ((pick -= o.second) <= 0.0) {
                next = o.first;
                break;
            }
        }
        const Edge e = Undirected(at, next);
        ways[e][at < next ? 0 : 1]++;
        driven += (point(next) - point(at)).norm();
        from = at;
        at = next;
        path.push_back(at);
    }
    if (stats) {
        stats->length_m = driven;
        for (const auto& [e, n] : ways) {
            const double len = (point(e.b) - point(e.a)).norm();
            if (n[0] + n[1] > 0) stats->distinct_street_m += len;
            if (n[0] > 0 && n[1] > 0) stats->both_ways_m += len;
        }
    }
    // Corners only: the first and last vertex and every change of direction.
    std::vector<Eigen::Vector2d> corners{point(path.front())};
    for (size_t k = 1; k + 1 < path.size(); ++k) {
        const Vertex a = path[k - 1], b = path[k], c = path[k + 1];
        const bool straight = (a.first == b.first && b.first == c.first) ||
                              (a.second == b.second && b.second == c.second);
        if (!straight) corners.push_back(point(b));
    }
    corners.push_back(point(path.back()));
    return corners;
}

}  // namespace coral::sim
