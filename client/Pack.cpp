#include "client/Pack.hpp"

#include <cstddef>
#include <cstring>

namespace coral::client {
namespace {

constexpr uint8_t kFloat32 = 7;

sensor_msgs::msg::PointField Field(const char* name, size_t offset) {
    sensor_msgs::msg::PointField f;
    f.name(name);
    f.offset(static_cast<uint32_t>(offset));
    f.datatype(kFloat32);
    f.count(1);
    return f;
}

// Copies the raw PCL points (their padding zeroed) into msg with the given fields.
template <typename PointT>
void PackRaw(const pcl::PointCloud<PointT>& cloud, std::vector<sensor_msgs::msg::PointField> fields,
             sensor_msgs::msg::PointCloud2& msg) {
    const size_t n = cloud.size();
    msg.fields(std::move(fields));
    msg.height(1);
    msg.width(static_cast<uint32_t>(n));
    msg.is_bigendian(false);
    msg.point_step(sizeof(PointT));
    msg.row_step(static_cast<uint32_t>(sizeof(PointT) * n));
    msg.is_dense(cloud.is_dense);
    auto& data = msg.data();
    data.assign(sizeof(PointT) * n, 0);
    for (size_t i = 0; i < n; ++i) {
        uint8_t* dst = data.data() + i * sizeof(PointT);
        for (const auto& f : msg.fields()) {
            std::memcpy(dst + f.offset(), reinterpret_cast<const uint8_t*>(&cloud[i]) + f.offset(),
                        4);
        }
    }
}

}  // namespace

void PackCloud(const pcl::PointCloud<pcl::PointXYZI>& cloud, sensor_msgs::msg::PointCloud2& msg) {
    PackRaw(cloud,
            {Field("x", offsetof(pcl::PointXYZI, x)), Field("y", offsetof(pcl::PointXYZI, y)),
             Field("z", offsetof(pcl::PointXYZI, z)),
             Field("intensity", offsetof(pcl::PointXYZI, intensity))},
            msg);
}

void PackCloud(const pcl::PointCloud<pcl::PointXYZ>& cloud, sensor_msgs::msg::PointCloud2& msg) {
    PackRaw(cloud,
            {Field("x", offsetof(pcl::PointXYZ, x)), Field("y", offsetof(pcl::PointXYZ, y)),
             Field("z", offsetof(pcl::PointXYZ, z))},
            msg);
}

Result<pcl::PointCloud<pcl::PointXYZI>> UnpackCloudXYZI(const sensor_msgs::msg::PointCloud2& msg) {
    auto cloud = msgconv::CloudFromMsg(msg);
    if (!cloud.ok()) return cloud.status();
    pcl::PointCloud<pcl::PointXYZI> out;
    out.reserve(cloud->size());
    for (const auto& p : *cloud) {
        pcl::PointXYZI q;
        q.x = p.x;
        q.y = p.y;
        q.z = p.z;
        q.intensity = p.intensity;
        out.push_back(q);
    }
    return out;
}

Result<pcl::PointCloud<pcl::PointXYZ>> UnpackCloudXYZ(const sensor_msgs::msg::PointCloud2& msg) {
    auto cloud = msgconv::CloudFromMsg(msg);
    if (!cloud.ok()) return cloud.status();
    pcl::PointCloud<pcl::PointXYZ> out;
    out.reserve(cloud->size());
    for (const auto& p : *cloud) out.push_back(pcl::PointXYZ(p.x, p.y, p.z));
    return out;
}

}  // namespace coral::client
