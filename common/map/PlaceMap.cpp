#include "common/map/PlaceMap.hpp"

#include <cmath>
#include <cstring>

#include "common/map/BinaryIo.hpp"
#include "common/map/Checksum.hpp"

namespace coral {
namespace {

constexpr char kMagic[8] = {'C', 'O', 'R', 'A', 'L', 'M', 'A', 'P'};
constexpr int kMaxDim = 1 << 16;

// Fixed part of the header (then the fingerprint string, the places and a CRC-32C).
struct FixedHeader {
    char magic[8];
    uint32_t version;
    uint32_t descriptor_dim;
    uint64_t count;
    int64_t created_unix_s;
    uint64_t file_size;  // total bytes, checksum included
};
static_assert(sizeof(FixedHeader) == 40);

size_t PlaceBytes(const Place& p, int dim) {
    return sizeof(float) * dim + sizeof(double) * 12 + sizeof(int32_t) + sizeof(int64_t) + 4 +
           p.run.size() + p.condition.size();
}

Status WritePlace(AtomicFileWriter& out, const Place& p) {
    Status s = out.Write(p.descriptor.data(), sizeof(float) * p.descriptor.size());
    // Pose as the top 3x4 of the matrix, row-major.
    double pose[12];
    const Eigen::Matrix4d m = p.T_world_lidar.matrix();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) pose[r * 4 + c] = m(r, c);
    if (s.ok()) s = out.Write(pose, sizeof(pose));
    if (s.ok()) s = WritePod(out, static_cast<int32_t>(p.frame));
    if (s.ok()) s = WritePod(out, static_cast<int64_t>(p.stamp));
    if (s.ok()) s = WriteString(out, p.run);
    if (s.ok()) s = WriteString(out, p.condition);
    return s;
}

}  // namespace

Status SavePlaceMap(const PlaceMap& map, const std::string& path) {
    if (map.descriptor_dim <= 0 || map.descriptor_dim > kMaxDim)
        return Status::BadInput("descriptor dimension " + std::to_string(map.descriptor_dim) +
                                " is out of range 1.." + std::to_string(kMaxDim));
    uint64_t size = sizeof(FixedHeader) + 2 + map.model_fingerprint.size() + sizeof(uint32_t);
    for (size_t i = 0; i < map.places.size(); ++i) {
        const Place& p = map.places[i];
        if (static_cast<int>(p.descriptor.size()) != map.descriptor_dim)
            return Status::BadInput("place " + std::to_string(i) + " has a " +
                                    std::to_string(p.descriptor.size()) + "-D descriptor, map is " +
                                    std::to_string(map.descriptor_dim) + "-D");
        for (float v : p.descriptor)
            if (!std::isfinite(v))
                return Status::BadInput("place " + std::to_string(i) +
                                        " has a non-finite descriptor");
        if (p.run.size() > 0xFFFF || p.condition.size() > 0xFFFF)
            return Status::BadInput("place " + std::to_string(i) +
                                    ": run or condition name too long");
        size += PlaceBytes(p, map.descriptor_dim);
    }
    FixedHeader h{};
    std::memcpy(h.magic, kMagic, sizeof(kMagic));
    h.version = kPlaceMapFormatVersion;
    h.descriptor_dim = static_cast<uint32_t>(map.descriptor_dim);
    h.count = map.places.size();
    h.created_unix_s = map.created_unix_s;
    h.file_size = size;

    AtomicFileWriter out;
    Status s = out.Open(path);
    if (s.ok()) s = WritePod(out, h);
    if (s.ok()) s = WriteString(out, map.model_fingerprint);
    for (size_t i = 0; s.ok() && i < map.places.size(); ++i) s = WritePlace(out, map.places[i]);
    if (s.ok() && out.bytes_written() + sizeof(uint32_t) != size)
        s = Status::Internal("map writer size mismatch");
    if (s.ok()) s = WritePod(out, out.crc());
    if (s.ok()) s = out.Commit();
    return s;
}

Result<PlaceMap> LoadPlaceMap(const std::string& path) { return LoadPlaceMap(path, 0); }

Result<PlaceMap> LoadPlaceMap(const std::string& path, int expected_dim) {
    auto bytes_or = ReadWholeFile(path);
    if (!bytes_or.ok()) return bytes_or.status();
    const std::vector<char>& bytes = *bytes_or;
    const std::string where = "map " + path + ": ";
    const size_t min_size = sizeof(FixedHeader) + 2 + sizeof(uint32_t);
    if (bytes.size() < min_size)
        return Status::BadInput(where + "truncated: " + std::to_string(bytes.size()) +
                                " bytes, a map file has at least " + std::to_string(min_size));
    FixedHeader h{};
    std::memcpy(&h, bytes.data(), sizeof(h));
    if (std::memcmp(h.magic, kMagic, sizeof(kMagic)) != 0)
        return Status::BadInput(where + "not a CORAL map file (bad magic)");
    if (h.version != kPlaceMapFormatVersion)
        return Status::BadInput(where + "format version " + std::to_string(h.version) +
                                ", this build reads version " +
                                std::to_string(kPlaceMapFormatVersion));
    if (h.file_size != bytes.size())
        return Status::BadInput(
            where + (bytes.size() < h.file_size ? "truncated: " : "size mismatch: ") +
            std::to_string(bytes.size()) + " bytes, header says " + std::to_string(h.file_size));
    uint32_t stored_crc = 0;
    std::memcpy(&stored_crc, bytes.data() + bytes.size() - 4, 4);
    const uint32_t crc = Crc32c(bytes.data(), bytes.size() - 4);
    if (crc != stored_crc)
        return Status::BadInput(where + "checksum mismatch (file is corrupted): stored " +
                                std::to_string(stored_crc) + ", computed " + std::to_string(crc));
    if (h.descriptor_dim == 0 || h.descriptor_dim > static_cast<uint32_t>(kMaxDim))
        return Status::BadInput(where + "descriptor dimension " + std::to_string(h.descriptor_dim) +
                                " is out of range");
    if (expected_dim > 0 && static_cast<int>(h.descriptor_dim) != expected_dim)
        return Status::BadInput(where + "descriptor dimension " + std::to_string(h.descriptor_dim) +
                                ", the model produces " + std::to_string(expected_dim) +
                                " (map built with another model?)");

    PlaceMap map;
    map.descriptor_dim = static_cast<int>(h.descriptor_dim);
    map.created_unix_s = h.created_unix_s;
    ByteReader in(bytes.data() + sizeof(h), bytes.size() - sizeof(h) - 4);
    map.model_fingerprint = in.String();
    const size_t min_place = sizeof(float) * map.descriptor_dim + 12 * 8 + 4 + 8 + 4;
    if (h.count > (bytes.size() / min_place) + 1)
        return Status::BadInput(where + "header claims " + std::to_string(h.count) +
                                " places, more than the file can hold");
    map.places.resize(h.count);
    for (Place& p : map.places) {
        p.descriptor.resize(map.descriptor_dim);
        in.Bytes(p.descriptor.data(), sizeof(float) * map.descriptor_dim);
        double pose[12];
        in.Bytes(pose, sizeof(pose));
        Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) m(r, c) = pose[r * 4 + c];
        p.T_world_lidar.matrix() = m;
        p.frame = in.Pod<int32_t>();
        p.stamp = in.Pod<int64_t>();
        p.run = in.String();
        p.condition = in.String();
        if (in.failed()) break;
    }
    if (in.failed() || in.pos() != bytes.size() - sizeof(h) - 4)
        return Status::BadInput(where + "place records do not match the header's count " +
                                std::to_string(h.count));
    return map;
}

}  // namespace coral
