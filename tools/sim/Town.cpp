#include "tools/sim/Town.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "tools/sim/Random.hpp"

namespace coral::sim {
namespace {

using Vec3f = Eigen::Vector3f;

Vec3f Srgb(int r, int g, int b) {
    auto lin = [](int c) { return std::pow(c / 255.f, 2.2f); };
    return Vec3f(lin(r), lin(g), lin(b));
}

const std::vector<Vec3f>& FacadePalette() {
    static const std::vector<Vec3f> p = {
        Srgb(226, 214, 190), Srgb(200, 180, 150), Srgb(160, 82, 60),   Srgb(150, 150, 150),
        Srgb(235, 235, 228), Srgb(170, 195, 215), Srgb(214, 170, 80),  Srgb(196, 110, 72),
        Srgb(110, 80, 62),   Srgb(170, 196, 160), Srgb(228, 150, 130), Srgb(120, 122, 128),
        Srgb(238, 220, 140), Srgb(90, 100, 120),  Srgb(200, 120, 150), Srgb(140, 160, 110)};
    return p;
}

const std::vector<Vec3f>& SignPalette() {
    static const std::vector<Vec3f> p = {
        Srgb(200, 30, 30),  Srgb(30, 70, 190),  Srgb(20, 150, 60),   Srgb(240, 200, 20),
        Srgb(240, 120, 20), Srgb(130, 40, 160), Srgb(240, 240, 240), Srgb(20, 160, 180)};
    return p;
}

Vec3f Jitter(const Vec3f& c, Rng& rng, float amount) {
    Vec3f out;
    const float common = static_cast<float>(rng.Uniform(-amount, amount));
    for (int k = 0; k < 3; ++k)
        out[k] =
            std::clamp(c[k] * (1.f + common + float(rng.Uniform(-amount, amount) * 0.3)), 0.f, 1.f);
    return out;
}

Material Plain(const Vec3f& albedo, float reflectivity) {
    Material m;
    m.albedo = albedo;
    m.reflectivity = reflectivity;
    return m;
}

Eigen::AlignedBox3d Box(double x0, double y0, double z0, double x1, double y1, double z1) {
    return Eigen::AlignedBox3d(
        Eigen::Vector3d(std::min(x0, x1), std::min(y0, y1), std::min(z0, z1)),
        Eigen::Vector3d(std::max(x0, x1), std::max(y0, y1), std::max(z0, z1)));
}

class TownBuilder {
  public:
    explicit TownBuilder(const WorldOptions& o) : rng_(Hash(o.seed, 0x746f776eull)) {
        t_.options = o;
        t_.objects.resize(2);
        t_.objects[kGroundId].id = kGroundId;
        t_.objects[kGroundId].cls = ObjectClass::kGround;
        for (int k = 0; k < 3; ++k) phase_[k] = rng_.Uniform(0.0, 6.283);
    }

    Town Build() {
        MakeGrid();
        MakeRoute();
        MakeBlocks();
        MakeStreetProps();
        return std::move(t_);
    }

  private:
    double BaseHeight(const Eigen::AlignedBox3d& b) const {
        double h = 1e9;
        for (double x : {b.min().x(), b.max().x()})
            for (double y : {b.min().y(), b.max().y()}) h = std::min(h, t_.Height(x, y));
        return h - 0.3;  // sink a little so that nothing floats on slopes
    }

    void MakeGrid() {
        const double avg = 68.0;
        const double edges = std::max(4.0, t_.options.route_length_m / avg);
        inner_ = std::clamp(static_cast<int>(std::ceil(edges / 4.0)) + 1, 2, 24);
        const int margin = std::clamp(t_.options.margin_blocks, 1, 4);
        const int n = inner_ + 2 * margin;
        nx_ = ny_ = n;
        first_ = margin;
        t_.inner_first = first_;
        t_.inner_cells = inner_;
        auto lines = [this](int count) {
            std::vector<double> v(count + 1, 0.0);
            for (int i = 1; i <= count; ++i) v[i] = v[i - 1] + rng_.Uniform(45.0, 95.0);
            const double mid = 0.5 * v.back();
            for (auto& x : v) x -= mid;
            return v;
        };
        t_.xs = lines(nx_);
        t_.ys = lines(ny_);
        const double pad = 60.0;
        t_.bounds = Eigen::AlignedBox2d(Eigen::Vector2d(t_.xs.front() - pad, t_.ys.front() - pad),
                                        Eigen::Vector2d(t_.xs.back() + pad, t_.ys.back() + pad));
    }

    // ---- route: boundary of a random hole-free group of blocks ----
    bool In(const std::set<std::pair<int, int>>& s, int i, int j) const {
        return s.count({i, j}) > 0;
    }

    bool Valid(const std::set<std::pair<int, int>>& s) const {
        // No pinch vertices (two cells touching only at a corner).
        for (int i = first_ - 1; i <= first_ + inner_; ++i) {
            for (int j = first_ - 1; j <= first_ + inner_; ++j) {
                const bool a = In(s, i, j), b = In(s, i + 1, j), c = In(s, i, j + 1),
                           d = In(s, i + 1, j + 1);
                if ((a && d && !b && !c) || (b && c && !a && !d)) return false;
            }
        }
        // No holes: the complement within a padded window is 4-connected.
        const int lo = first_ - 1, hi = first_ + inner_;
        std::set<std::pair<int, int>> seen;
        std::vector<std::pair<int, int>> stack{{lo, lo}};
        seen.insert({lo, lo});
        while (!stack.empty()) {
            auto [i, j] = stack.back();
            stack.pop_back();
            const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
            for (int k = 0; k < 4; ++k) {
                const int a = i + di[k], b = j + dj[k];
                if (a < lo || b < lo || a > hi || b > hi || In(s, a, b) || seen.count({a, b}))
                    continue;
                seen.insert({a, b});
                stack.push_back({a, b});
            }
        }
        const int total = (hi - lo + 1) * (hi - lo + 1);
        return static_cast<int>(seen.size() + s.size()) == total;
    }

    double Perimeter(const std::set<std::pair<int, int>>& s) const {
        double p = 0.0;
        for (auto [i, j] : s) {
            const double w = t_.xs[i + 1] - t_.xs[i], h = t_.ys[j + 1] - t_.ys[j];
            if (!In(s, i, j - 1)) p += w;
            if (!In(s, i, j + 1)) p += w;
            if (!In(s, i - 1, j)) p += h;
            if (!In(s, i + 1, j)) p += h;
        }
        return p;
    }

    void MakeRoute() {
        std::set<std::pair<int, int>> cells;
        const int c = first_ + inner_ / 2;
        cells.insert({c, c});
        // Grow while the loop stays within the target length (a run must be able to close it).
        const double target = t_.options.route_length_m;
        for (int iter = 0; iter < 400 && Perimeter(cells) < 0.9 * target; ++iter) {
            std::vector<std::pair<int, int>> cand;
            for (auto [i, j] : cells) {
                const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
                for (int k = 0; k < 4; ++k) {
                    const int a = i + di[k], b = j + dj[k];
                    if (a < first_ || b < first_ || a >= first_ + inner_ || b >= first_ + inner_)
                        continue;
                    if (!In(cells, a, b)) cand.push_back({a, b});
                }
            }
            std::sort(cand.begin(), cand.end());
            cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
            // Random order (Fisher-Yates with the town's generator), first acceptable one wins.
            for (size_t k = cand.size(); k > 1; --k) std::swap(cand[k - 1], cand[rng_.Next() % k]);
            bool grown = false;
            for (const auto& pick : cand) {
                auto next = cells;
                next.insert(pick);
                if (Perimeter(next) <= target && Valid(next)) {
                    cells = std::move(next);
                    grown = true;
                    break;
                }
            }
            if (!grown) break;
        }
        // Directed CCW boundary edges, vertex (i, j) = (xs[i], ys[j]).
        std::map<std::pair<int, int>, std::pair<int, int>> next_vertex;
        for (auto [i, j] : cells) {
            if (!In(cells, i, j - 1)) next_vertex[{i, j}] = {i + 1, j};
            if (!In(cells, i + 1, j)) next_vertex[{i + 1, j}] = {i + 1, j + 1};
            if (!In(cells, i, j + 1)) next_vertex[{i + 1, j + 1}] = {i, j + 1};
            if (!In(cells, i - 1, j)) next_vertex[{i, j + 1}] = {i, j};
        }
        std::vector<std::pair<int, int>> loop;
        auto start = next_vertex.begin()->first;
        auto v = start;
        do {
            loop.push_back(v);
            v = next_vertex.at(v);
        } while (v != start && loop.size() <= next_vertex.size());
        // Keep corners only.
        const size_t n = loop.size();
        for (size_t k = 0; k < n; ++k) {
            auto a = loop[(k + n - 1) % n], b = loop[k], cc = loop[(k + 1) % n];
            const bool straight = (a.first == b.first && b.first == cc.first) ||
                                  (a.second == b.second && b.second == cc.second);
            if (!straight) t_.route.emplace_back(t_.xs[b.first], t_.ys[b.second]);
        }
        route_cells_ = cells;
    }

    // ---- blocks ----
    void MakeBlocks() {
        t_.blocks.assign(nx_ * ny_, BlockKind::kDense);
        const int templates = 2;
        std::vector<uint64_t> template_seed(templates);
        for (auto& s : template_seed) s = rng_.Next();
        for (int j = 0; j < ny_; ++j) {
            for (int i = 0; i < nx_; ++i) {
                Rng br(Hash(t_.options.seed, 0x626c6bull, i, j));
                const double u = br.Uniform();
                const double open = t_.options.open_fraction, alike = t_.options.lookalike_fraction;
                BlockKind kind;
                uint64_t layout_seed = br.Next();
                if (u < open) {
                    const double v = br.Uniform();
                    kind = v < 0.45 ? BlockKind::kPark
                                    : (v < 0.75 ? BlockKind::kLot : BlockKind::kField);
                } else if (u < open + alike) {
                    kind = BlockKind::kDense;
                    layout_seed = template_seed[br.Next() % templates];
                } else if (u < open + alike + 0.22) {
                    kind = BlockKind::kHouses;
                } else if (u < open + alike + 0.32) {
                    kind = BlockKind::kIndustrial;
                } else {
                    kind = BlockKind::kDense;
                }
                t_.blocks[i + j * nx_] = kind;
                Rng lr(layout_seed);
                FillBlock(i, j, kind, lr);
            }
        }
    }

    Material FacadeMaterial(Rng& r, BlockKind kind) {
        Material m;
        const auto& pal = FacadePalette();
        m.albedo = Jitter(pal[r.Next() % pal.size()], r, 0.12f);
        m.reflectivity = static_cast<float>(r.Uniform(0.25, 0.6));
        m.floor_height_m = static_cast<float>(kind == BlockKind::kIndustrial ? r.Uniform(4.5, 6.0)
                                                                             : r.Uniform(2.9, 3.6));
        m.window_spacing_m = static_cast<float>(
            kind == BlockKind::kIndustrial ? r.Uniform(5.0, 9.0) : r.Uniform(2.2, 4.2));
        m.window_width_frac = static_cast<float>(r.Uniform(0.3, 0.7));
        m.window_height_frac = static_cast<float>(
            kind == BlockKind::kIndustrial ? r.Uniform(0.15, 0.3) : r.Uniform(0.35, 0.65));
        const float glass = static_cast<float>(r.Uniform(0.04, 0.16));
        m.window_albedo = Vec3f(glass, glass * 1.1f, glass * 1.3f);
        m.trim_albedo = SignPalette()[r.Next() % SignPalette().size()];
        m.shop_band = kind == BlockKind::kDense && r.Chance(0.45);
        return m;
    }

    Vec3f RoofColour(Rng& r) {
        static const std::vector<Vec3f> roofs = {Srgb(70, 70, 72), Srgb(110, 105, 100),
                                                 Srgb(150, 70, 50), Srgb(60, 65, 80),
                                                 Srgb(130, 130, 125)};
        return roofs[r.Next() % roofs.size()];
    }

    void AddBox(ObjectClass cls, const Material& m, const Eigen::AlignedBox3d& b) {
        const int32_t id = t_.AddObject(cls, m, b);
        t_.boxes.push_back({id, b});
    }

    // A building with its footprint [x0,x1]x[y0,y1], height above its base.
    void AddBuilding(double x0, double y0, double x1, double y1, double height, BlockKind kind,
                     Rng& r, int front_axis, int front_sign) {
        auto box = Box(x0, y0, 0, x1, y1, 0);
        const double base = BaseHeight(box);
        box.min().z() = base;
        box.max().z() = base + 0.3 + height;
        Material m = FacadeMaterial(r, kind);
        // The roof colour is kept in trim for gabled houses; flat roofs use a dark bitumen.
        const int32_t id = t_.AddObject(ObjectClass::kBuilding, m, box);
        t_.boxes.push_back({id, box});
        const double top = box.max().z();
        if (kind == BlockKind::kHouses) {
            auto roof = Box(x0 - 0.3, y0 - 0.3, top, x1 + 0.3, y1 + 0.3, top + r.Uniform(1.8, 3.5));
            const int32_t rid = t_.AddObject(ObjectClass::kRoof, Plain(RoofColour(r), 0.3f), roof);
            t_.gables.push_back({rid, roof});
            return;
        }
        // Stepped tops, roof boxes and billboards make places distinguishable.
        if (height > 12 && r.Chance(0.3)) {
            const double sx = (x1 - x0) * r.Uniform(0.15, 0.3),
                         sy = (y1 - y0) * r.Uniform(0.15, 0.3);
            Material m2 = m;
            m2.albedo = Jitter(m.albedo, r, 0.1f);
            AddBox(ObjectClass::kBuilding, m2,
                   Box(x0 + sx, y0 + sy, top - 0.1, x1 - sx, y1 - sy, top + r.Uniform(3.0, 9.0)));
        } else if (r.Chance(0.35)) {
            const double cx = r.Uniform(x0 + 2, std::max(x0 + 2.1, x1 - 4)),
                         cy = r.Uniform(y0 + 2, std::max(y0 + 2.1, y1 - 4));
            AddBox(ObjectClass::kRoof, Plain(Srgb(120, 120, 120), 0.4f),
                   Box(cx, cy, top - 0.1, cx + r.Uniform(1.5, 3.5), cy + r.Uniform(1.5, 3.5),
                       top + r.Uniform(1.2, 3.0)));
        }
        if (kind == BlockKind::kDense && r.Chance(0.18)) {
            // Billboard on the street facade, 1 to 2 floors up.
            Material sm = Plain(SignPalette()[r.Next() % SignPalette().size()], 0.7f);
            const double z0 = base + r.Uniform(4.0, 7.0), z1 = z0 + r.Uniform(1.5, 3.0);
            if (front_axis == 1) {  // facade faces +-y
                const double y = front_sign > 0 ? y1 : y0;
                const double cx = r.Uniform(x0 + 1, std::max(x0 + 1.1, x1 - 5));
                AddBox(ObjectClass::kSign, sm,
                       Box(cx, y, z0, cx + r.Uniform(2.5, 5.0), y + front_sign * 0.3, z1));
            } else {
                const double x = front_sign > 0 ? x1 : x0;
                const double cy = r.Uniform(y0 + 1, std::max(y0 + 1.1, y1 - 5));
                AddBox(ObjectClass::kSign, sm,
                       Box(x, cy, z0, x + front_sign * 0.3, cy + r.Uniform(2.5, 5.0), z1));
            }
        }
    }

    void AddTree(double x, double y, Rng& r, double max_crown) {
        Tree tree;
        tree.base = Eigen::Vector3d(x, y, t_.Height(x, y) - 0.1);
        tree.trunk_height_m = r.Uniform(1.8, 3.2);
        tree.trunk_radius_m = r.Uniform(0.12, 0.25);
        tree.crown_radius_m = std::min(max_crown, r.Uniform(1.6, 3.4));
        tree.shape_seed = r.Next();
        const double R = tree.crown_radius_m;
        const double top = tree.base.z() + tree.trunk_height_m + 2 * R;
        Material trunk = Plain(Srgb(90, 70, 55), 0.35f);
        Material crown = Plain(Jitter(Srgb(70, 120, 50), r, 0.2f), 0.5f);
        tree.trunk_id = t_.AddObject(ObjectClass::kTreeTrunk, trunk,
                                     Box(x - 0.3, y - 0.3, tree.base.z(), x + 0.3, y + 0.3,
                                         tree.base.z() + tree.trunk_height_m + R));
        tree.crown_id = t_.AddObject(
            ObjectClass::kTreeCrown, crown,
            Box(x - R, y - R, tree.base.z() + tree.trunk_height_m * 0.8, x + R, y + R, top));
        t_.trees.push_back(tree);
    }

    // Buildings along one side of a block. along = 0: the row runs along x; front at
    // coordinate `front`, growing towards `inward` (+1/-1).
    void Row(int along, double from, double to, double front, int inward, double max_depth,
             BlockKind kind, Rng& r) {
        double cursor = from;
        while (cursor < to - 5.0) {
            double w, depth, height, setback;
            if (kind == BlockKind::kHouses) {
                w = r.Uniform(8, 13);
                depth = r.Uniform(8, 12);
                height = r.Uniform(3.0, 7.0);
                setback = r.Uniform(3.0, 6.0);
            } else if (kind == BlockKind::kIndustrial) {
                w = r.Uniform(20, 45);
                depth = r.Uniform(15, 30);
                height = r.Uniform(5.0, 11.0);
                setback = r.Uniform(4.0, 9.0);
            } else {
                w = r.Uniform(8, 26);
                depth = r.Uniform(10, 18);
                const int floors = r.Chance(0.06) ? r.Int(10, 16) : r.Int(2, 8);
                height = floors * 3.2 + r.Uniform(0.0, 1.5);
                setback = r.Chance(0.7) ? r.Uniform(0.0, 0.5) : r.Uniform(1.0, 3.0);
            }
            w = std::min(w, to - cursor);
            depth = std::min(depth, max_depth);
            if (w < 5.0 || depth < 5.0) break;
            const double f0 = front + inward * setback, f1 = f0 + inward * depth;
            const int front_sign = -inward;
            if (along == 0) {
                AddBuilding(cursor, std::min(f0, f1), cursor + w, std::max(f0, f1), height, kind, r,
                            1, front_sign);
            } else {
                AddBuilding(std::min(f0, f1), cursor, std::max(f0, f1), cursor + w, height, kind, r,
                            0, front_sign);
            }
            if (kind == BlockKind::kHouses && r.Chance(0.5)) {
                const double mid = cursor + w * 0.5, off = front + inward * setback * 0.45;
                if (along == 0)
                    AddTree(mid, off, r, 2.2);
                else
                    AddTree(off, mid, r, 2.2);
            }
            cursor += w;
            const double g = r.Uniform();
            if (kind == BlockKind::kDense)
                cursor += g < 0.55 ? 0.0 : (g < 0.88 ? r.Uniform(2.0, 7.0) : r.Uniform(10.0, 20.0));
            else if (kind == BlockKind::kHouses)
                cursor += r.Uniform(3.0, 8.0);
            else
                cursor += r.Uniform(6.0, 20.0);
        }
    }

    void Fence(double x0, double y0, double x1, double y1, double height, const Material& m,
               Rng& r) {
        // Straight wall from (x0,y0) to (x1,y1) (axis aligned) with gaps for gates.
        const bool along_x = std::abs(y1 - y0) < std::abs(x1 - x0);
        const double a0 = along_x ? std::min(x0, x1) : std::min(y0, y1);
        const double a1 = along_x ? std::max(x0, x1) : std::max(y0, y1);
        double cursor = a0;
        while (cursor < a1 - 1.0) {
            const double len = std::min(a1 - cursor, r.Uniform(10.0, 30.0));
            const double c = along_x ? y0 : x0;
            Eigen::AlignedBox3d b = along_x ? Box(cursor, c - 0.1, 0, cursor + len, c + 0.1, 0)
                                            : Box(c - 0.1, cursor, 0, c + 0.1, cursor + len, 0);
            const double base = BaseHeight(b);
            b.min().z() = base;
            b.max().z() = base + 0.3 + height;
            AddBox(ObjectClass::kWall, m, b);
            cursor += len + r.Uniform(3.0, 6.0);
        }
    }

    void FillBlock(int i, int j, BlockKind kind, Rng& r) {
        const double e = t_.road_half_width_m + t_.sidewalk_m;
        const double x0 = t_.xs[i] + e, x1 = t_.xs[i + 1] - e, y0 = t_.ys[j] + e,
                     y1 = t_.ys[j + 1] - e;
        const double wx = x1 - x0, wy = y1 - y0;
        switch (kind) {
            case BlockKind::kDense:
            case BlockKind::kHouses:
            case BlockKind::kIndustrial: {
                const double corner = kind == BlockKind::kDense ? 16.0 : 12.0;
                const double dx = std::min(0.5 * wy - 1.0, 30.0),
                             dy = std::min(0.5 * wx - 1.0, 30.0);
                Row(0, x0, x1, y0, +1, dx, kind, r);
                Row(0, x0, x1, y1, -1, dx, kind, r);
                Row(1, y0 + corner, y1 - corner, x0, +1, dy, kind, r);
                Row(1, y0 + corner, y1 - corner, x1, -1, dy, kind, r);
                if (kind == BlockKind::kIndustrial && r.Chance(0.7)) {
                    Material m = Plain(Srgb(150, 150, 140), 0.5f);
                    Fence(x0, y0 + 0.5, x1, y0 + 0.5, 2.0, m, r);
                    Fence(x0 + 0.5, y0, x0 + 0.5, y1, 2.0, m, r);
                }
                break;
            }
            case BlockKind::kPark: {
                const int n = r.Int(4, 14);
                for (int k = 0; k < n; ++k)
                    AddTree(r.Uniform(x0 + 3, x1 - 3), r.Uniform(y0 + 3, y1 - 3), r, 3.4);
                if (r.Chance(0.5)) {
                    Material m = Plain(Srgb(140, 120, 100), 0.4f);
                    Fence(x0, y1 - 0.5, x1, y1 - 0.5, 0.6, m, r);
                }
                break;
            }
            case BlockKind::kLot: {
                // Parking lot: a kiosk and a few light poles.
                AddBuilding(x0 + 4, y0 + 4, x0 + 10, y0 + 8, 2.8, BlockKind::kDense, r, 1, -1);
                for (double x = x0 + 12; x < x1 - 5; x += 18.0) {
                    AddLamp(Eigen::Vector2d(x, 0.5 * (y0 + y1)), Eigen::Vector2d(0, 1));
                }
                break;
            }
            case BlockKind::kField:
                if (r.Chance(0.4))
                    AddTree(r.Uniform(x0 + 3, x1 - 3), r.Uniform(y0 + 3, y1 - 3), r, 3.0);
                break;
        }
    }

    // ---- street furniture ----
    void AddLamp(const Eigen::Vector2d& p, const Eigen::Vector2d& toward_road) {
        const double g = t_.Height(p.x(), p.y());
        const double h = 7.0;
        Material pole = Plain(Srgb(80, 85, 90), 0.5f);
        AddBox(ObjectClass::kPole, pole,
               Box(p.x() - 0.09, p.y() - 0.09, g - 0.2, p.x() + 0.09, p.y() + 0.09, g + h));
        const Eigen::Vector2d q = p + toward_road * 1.4;
        Material head = Plain(Srgb(220, 220, 200), 0.6f);
        head.emission = 1.0f;
        AddBox(ObjectClass::kLamp, head,
               Box(std::min(p.x(), q.x()) - 0.18, std::min(p.y(), q.y()) - 0.18, g + h - 0.25,
                   std::max(p.x(), q.x()) + 0.18, std::max(p.y(), q.y()) + 0.18, g + h));
        t_.lamp_lights.emplace_back(q.x(), q.y(), g + h - 0.5);
    }

    void AddSign(const Eigen::Vector2d& p, const Eigen::Vector2d& facing, Rng& r) {
        const double g = t_.Height(p.x(), p.y());
        AddBox(ObjectClass::kPole, Plain(Srgb(150, 150, 155), 0.6f),
               Box(p.x() - 0.04, p.y() - 0.04, g - 0.2, p.x() + 0.04, p.y() + 0.04, g + 2.6));
        const Eigen::Vector2d side(-facing.y(), facing.x());
        const double s = r.Uniform(0.3, 0.45);
        const Eigen::Vector2d a = p + side * s - facing * 0.05, b = p - side * s + facing * 0.02;
        Material m = Plain(SignPalette()[r.Next() % SignPalette().size()], 0.9f);
        AddBox(ObjectClass::kSign, m,
               Box(a.x(), a.y(), g + 2.0, b.x(), b.y(), g + 2.0 + r.Uniform(0.6, 0.9)));
    }

    void MakeStreetProps() {
        const double rh = t_.road_half_width_m;
        for (int orient = 0; orient < 2; ++orient) {
            const auto& lines = orient == 0 ? t_.xs : t_.ys;  // line coordinate
            const auto& cross = orient == 0 ? t_.ys : t_.xs;  // segment ends
            for (size_t k = 0; k < lines.size(); ++k) {
                for (size_t s = 0; s + 1 < cross.size(); ++s) {
                    for (int side = -1; side <= 1; side += 2) {
                        Rng r(Hash(t_.options.seed, 0x737472ull, orient * 1000 + k,
                                   s * 2 + (side > 0)));
                        const double a0 = cross[s] + rh + t_.sidewalk_m + 1.5;
                        const double a1 = cross[s + 1] - rh - t_.sidewalk_m - 1.5;
                        auto at = [&](double along, double offset) {
                            const double c = lines[k] + side * offset;
                            return orient == 0 ? Eigen::Vector2d(c, along)
                                               : Eigen::Vector2d(along, c);
                        };
                        const Eigen::Vector2d to_road =
                            orient == 0 ? Eigen::Vector2d(-side, 0) : Eigen::Vector2d(0, -side);
                        // Lamps on alternating sides, ~30 m apart.
                        if (((s + k) % 2 == 0) == (side > 0)) {
                            for (double a = a0 + r.Uniform(0, 10); a < a1; a += r.Uniform(26, 34))
                                AddLamp(at(a, rh + 0.4), to_road);
                        }
                        if (r.Chance(0.45)) {
                            for (double a = a0 + r.Uniform(2, 8); a < a1 - 2; a += r.Uniform(9, 14))
                                AddTree(at(a, rh + 1.6)[0], at(a, rh + 1.6)[1], r, 2.6);
                        }
                        if (r.Chance(0.5)) {
                            const double heading = orient == 0 ? (side > 0 ? M_PI / 2 : -M_PI / 2)
                                                               : (side > 0 ? M_PI : 0.0);
                            for (double a = a0 + 8 + r.Uniform(0, 3); a < a1 - 8;
                                 a += r.Uniform(5.8, 7.5))
                                t_.parking.push_back({at(a, rh - 1.0), heading});
                        }
                        if (r.Chance(0.4))
                            AddSign(at(a0 + 0.5, rh + 0.6), -to_road.unitOrthogonal(), r);
                        if (r.Chance(0.07)) {
                            // Bus shelter.
                            const double a = r.Uniform(a0 + 10, std::max(a0 + 11, a1 - 10));
                            const Eigen::Vector2d p = at(a, rh + 2.2), q = at(a + 3.5, rh + 2.9);
                            const double g = t_.Height(p.x(), p.y());
                            AddBox(ObjectClass::kWall, Plain(Srgb(120, 150, 160), 0.2f),
                                   Box(p.x(), p.y(), g - 0.2, q.x(), q.y(), g + 2.5));
                        }
                    }
                }
            }
        }
    }

    Town t_;
    Rng rng_;
    double phase_[3];
    int nx_ = 0, ny_ = 0, inner_ = 0, first_ = 0;
    std::set<std::pair<int, int>> route_cells_;
};

}  // namespace

int32_t Town::AddObject(ObjectClass cls, const Material& m, const Eigen::AlignedBox3d& box) {
    SimObject o;
    o.id = static_cast<int32_t>(objects.size());
    o.cls = cls;
    o.material = m;
    o.box = box;
    objects.push_back(o);
    return o.id;
}

double Town::Height(double x, double y) const {
    const double a = options.terrain_amplitude_m;
    const double s = static_cast<double>(options.seed % 1000) * 0.37;
    return a * (0.6 * std::sin(x / 170.0 + s) * std::cos(y / 210.0 + 0.5 * s) +
                0.4 * std::sin((x + y) / 97.0 + 1.7 * s));
}

Eigen::Vector2d Town::Gradient(double x, double y) const {
    const double e = 0.5;
    return Eigen::Vector2d((Height(x + e, y) - Height(x - e, y)) / (2 * e),
                           (Height(x, y + e) - Height(x, y - e)) / (2 * e));
}

BlockKind Town::BlockAt(double x, double y) const {
    if (x < xs.front() || x >= xs.back() || y < ys.front() || y >= ys.back())
        return BlockKind::kField;
    const int i = static_cast<int>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin()) - 1;
    const int j = static_cast<int>(std::upper_bound(ys.begin(), ys.end(), y) - ys.begin()) - 1;
    return blocks[i + j * (static_cast<int>(xs.size()) - 1)];
}

static double NearestSigned(const std::vector<double>& lines, double v) {
    auto it = std::lower_bound(lines.begin(), lines.end(), v);
    double best = 1e9;
    if (it != lines.end()) best = v - *it;
    if (it != lines.begin() && std::abs(v - *(it - 1)) < std::abs(best)) best = v - *(it - 1);
    return best;
}

double Town::NearestStreetDx(double x) const { return NearestSigned(xs, x); }
double Town::NearestStreetDy(double y) const { return NearestSigned(ys, y); }

double Town::RouteLength() const {
    double L = 0.0;
    for (size_t k = 0; k < route.size(); ++k)
        L += (route[(k + 1) % route.size()] - route[k]).norm();
    return L;
}

Town BuildTown(const WorldOptions& options) { return TownBuilder(options).Build(); }

}  // namespace coral::sim
