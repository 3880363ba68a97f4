#pragma once
// Triangle soup with one object id per triangle, and the few shapes the town is made of.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace coral::sim {

struct Mesh {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<Eigen::Vector3i> triangles;
    std::vector<int32_t> tri_object;  // per triangle

    int AddVertex(const Eigen::Vector3d& p);
    void AddTriangle(int a, int b, int c, int32_t object);
    void AddQuad(int a, int b, int c, int d, int32_t object);  // a b c d counter-clockwise
    void AddBox(const Eigen::AlignedBox3d& box, int32_t object);
    // Box given in an object frame, placed by T_world_object.
    void AddBox(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& T_world_object,
                int32_t object);
    // n-sided prism (cylinder) from p0 to p1.
    void AddPrism(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, int sides,
                  int32_t object);
    // Icosphere (one subdivision, 80 triangles) with per-vertex radius scale from `bump`.
    void AddBlob(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, uint64_t seed,
                 double bump, int32_t object);
    // Pitched roof over `base` (z from base.min.z to ridge at base.max.z), ridge along the longer
    // side.
    void AddGable(const Eigen::AlignedBox3d& base, int32_t object);
};

}  // namespace coral::sim
