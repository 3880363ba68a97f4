#include "tools/sim/Mesh.hpp"

#include <map>

#include "tools/sim/Random.hpp"

namespace coral::sim {

int Mesh::AddVertex(const Eigen::Vector3d& p) {
    vertices.push_back(p.cast<float>());
    return static_cast<int>(vertices.size()) - 1;
}

void Mesh::AddTriangle(int a, int b, int c, int32_t object) {
    triangles.emplace_back(a, b, c);
    tri_object.push_back(object);
}

void Mesh::AddQuad(int a, int b, int c, int d, int32_t object) {
    AddTriangle(a, b, c, object);
    AddTriangle(a, c, d, object);
}

void Mesh::AddBox(const Eigen::AlignedBox3d& box, int32_t object) {
    AddBox(box, Eigen::Isometry3d::Identity(), object);
}

void Mesh::AddBox(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& T, int32_t object) {
    int v[8];
    for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d p((k & 1) ? box.max().x() : box.min().x(),
                                (k & 2) ? box.max().y() : box.min().y(),
                                (k & 4) ? box.max().z() : box.min().z());
        v[k] = AddVertex(T * p);
    }
    AddQuad(v[0], v[2], v[3], v[1], object);  // bottom
    AddQuad(v[4], v[5], v[7], v[6], object);  // top
    AddQuad(v[0], v[1], v[5], v[4], object);  // -y
    AddQuad(v[2], v[6], v[7], v[3], object);  // +y
    AddQuad(v[0], v[4], v[6], v[2], object);  // -x
    AddQuad(v[1], v[3], v[7], v[5], object);  // +x
}

void Mesh::AddPrism(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, int sides,
                    int32_t object) {
    const Eigen::Vector3d axis = (p1 - p0).normalized();
    const Eigen::Vector3d u = axis.unitOrthogonal(), w = axis.cross(u);
    std::vector<int> bottom(sides), top(sides);
    for (int k = 0; k < sides; ++k) {
        const double a = 2.0 * M_PI * k / sides;
        const Eigen::Vector3d off = radius * (std::cos(a) * u + std::sin(a) * w);
        bottom[k] = AddVertex(p0 + off);
        top[k] = AddVertex(p1 + off);
    }
    for (int k = 0; k < sides; ++k) {
        const int n = (k + 1) % sides;
        AddQuad(bottom[k], bottom[n], top[n], top[k], object);
    }
    for (int k = 1; k + 1 < sides; ++k) AddTriangle(top[0], top[k], top[k + 1], object);
}

void Mesh::AddBlob(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, uint64_t seed,
                   double bump, int32_t object) {
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                      {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                      {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                      {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                      {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                      {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (auto& p : v) p.normalize();
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
        auto key = std::make_pair(std::min(a, b), std::max(a, b));
        auto it = mid.find(key);
        if (it != mid.end()) return it->second;
        v.push_back((v[a] + v[b]).normalized());
        return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> f2;
    for (const auto& tri : f) {
        const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                  c = midpoint(tri[2], tri[0]);
        f2.insert(f2.end(), {{tri[0], a, c}, {tri[1], b, a}, {tri[2], c, b}, {a, b, c}});
    }
    const int base = static_cast<int>(vertices.size());
    for (size_t k = 0; k < v.size(); ++k) {
        const double s = 1.0 + bump * (ToUnit(Hash(seed, k)) - 0.5) * 2.0;
        AddVertex(centre + (v[k].cwiseProduct(radii)) * s);
    }
    for (const auto& tri : f2) AddTriangle(base + tri[0], base + tri[1], base + tri[2], object);
}

void Mesh::AddGable(const Eigen::AlignedBox3d& b, int32_t object) {
    const double z0 = b.min().z(), z1 = b.max().z();
    const bool ridge_x = (b.max().x() - b.min().x()) >= (b.max().y() - b.min().y());
    const double x0 = b.min().x(), x1 = b.max().x(), y0 = b.min().y(), y1 = b.max().y();
    const int c00 = AddVertex({x0, y0, z0}), c10 = AddVertex({x1, y0, z0}),
              c11 = AddVertex({x1, y1, z0}), c01 = AddVertex({x0, y1, z0});
    if (ridge_x) {
        const double ym = 0.5 * (y0 + y1);
        const int r0 = AddVertex({x0, ym, z1}), r1 = AddVertex({x1, ym, z1});
        AddQuad(c00, c10, r1, r0, object);
        AddQuad(c11, c01, r0, r1, object);
        AddTriangle(c01, c00, r0, object);
        AddTriangle(c10, c11, r1, object);
    } else {
        const double xm = 0.5 * (x0 + x1);
        const int r0 = AddVertex({xm, y0, z1}), r1 = AddVertex({xm, y1, z1});
        AddQuad(c10, c11, r1, r0, object);
        AddQuad(c01, c00, r0, r1, object);
        AddTriangle(c00, c10, r0, object);
        AddTriangle(c11, c01, r1, object);
    }
    AddQuad(c00, c01, c11, c10, object);
}

}  // namespace coral::sim
