#include "common/map/PlaceMap.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <stdexcept>

#include "common/core/Checksum.hpp"
#include "common/core/InputFile.hpp"
#include "common/map/BinaryIo.hpp"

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
           p.run.size() + p.condition.size() + sizeof(uint32_t) + p.geometry.size();
}

// Format 2: the geometry window after the fingerprint; format 3 adds its sampling byte.
constexpr size_t kWindowBytes = 2 + 2 + 8 + 1 + 8 + 8 + 1;

Status WriteWindow(AtomicFileWriter& out, const GeometryWindow& w) {
    Status s = WritePod(out, static_cast<uint16_t>(w.rows));
    if (s.ok()) s = WritePod(out, static_cast<uint16_t>(w.cols));
    if (s.ok()) s = WritePod(out, w.cell_size_m);
    if (s.ok()) s = WritePod(out, static_cast<uint8_t>(w.forward ? 1 : 0));
    if (s.ok()) s = WritePod(out, w.min_height_m);
    if (s.ok()) s = WritePod(out, w.max_height_m);
    if (s.ok()) s = WritePod(out, static_cast<uint8_t>(w.sampling));
    return s;
}

Status ReadWindow(FileReader& in, GeometryWindow& w, uint32_t version, const std::string& where) {
    w.rows = in.Pod<uint16_t>();
    w.cols = in.Pod<uint16_t>();
    w.cell_size_m = in.Pod<double>();
    w.forward = in.Pod<uint8_t>() != 0;
    w.min_height_m = in.Pod<double>();
    w.max_height_m = in.Pod<double>();
    w.sampling = GeometrySampling::kHighest;
    if (version >= 3) {
        const auto sampling = in.Pod<uint8_t>();
        if (!in.failed() && sampling > static_cast<uint8_t>(GeometrySampling::kMean))
            return Status::BadInput(where + "unknown geometry sampling " +
                                    std::to_string(sampling));
        w.sampling = static_cast<GeometrySampling>(sampling);
    }
    if (in.failed()) return Status::BadInput(where + "truncated geometry window");
    if (w.rows == 0) return Status::Ok();
    if (w.cols == 0 || !(w.cell_size_m > 0) || !std::isfinite(w.cell_size_m) ||
        !std::isfinite(w.min_height_m) || !std::isfinite(w.max_height_m) ||
        !(w.max_height_m > w.min_height_m))
        return Status::BadInput(where + "bad geometry window (" + std::to_string(w.rows) + " x " +
                                std::to_string(w.cols) + " cells of " +
                                std::to_string(w.cell_size_m) + " m)");
    return Status::Ok();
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
    if (s.ok()) s = WritePod(out, static_cast<uint32_t>(p.geometry.size()));
    if (s.ok()) s = out.Write(p.geometry.data(), p.geometry.size());
    return s;
}

// Smallest possible place record: empty run and condition names (and geometry).
uint64_t MinPlaceBytes(uint64_t dim, uint32_t version) {
    return sizeof(float) * dim + sizeof(double) * 12 + sizeof(int32_t) + sizeof(int64_t) + 2 + 2 +
           (version >= 2 ? sizeof(uint32_t) : 0);
}

Result<PlaceMap> ReadMapFile(const std::string& path, int expected_dim, uint64_t max_bytes) {
    auto file_or = InputFile::Open(path);
    if (!file_or.ok()) return file_or.status();
    const InputFile& file = *file_or;
    const uint64_t size = file.size();
    const std::string where = "map " + path + ": ";
    const size_t min_size = sizeof(FixedHeader) + 2 + sizeof(uint32_t);
    if (size < min_size)
        return Status::BadInput(where + "truncated: " + std::to_string(size) +
                                " bytes, a map file has at least " + std::to_string(min_size));
    // The fixed header first: nothing is allocated for the rest until it is plausible.
    FixedHeader h{};
    if (Status s = file.ReadExact(0, &h, sizeof(h)); !s.ok()) return s;
    if (std::memcmp(h.magic, kMagic, sizeof(kMagic)) != 0)
        return Status::BadInput(where + "not a CORAL map file (bad magic)");
    if (h.version < 1 || h.version > kPlaceMapFormatVersion)
        return Status::BadInput(where + "format version " + std::to_string(h.version) +
                                ", this build reads versions 1 to " +
                                std::to_string(kPlaceMapFormatVersion));
    if (h.file_size != size)
        return Status::BadInput(where + (size < h.file_size ? "truncated: " : "size mismatch: ") +
                                std::to_string(size) + " bytes, header says " +
                                std::to_string(h.file_size));
    if (Status s = file.CheckSize(max_bytes); !s.ok())
        return Status::BadInput("map " + s.message());
    if (h.descriptor_dim == 0 || h.descriptor_dim > static_cast<uint32_t>(kMaxDim))
        return Status::BadInput(where + "descriptor dimension " + std::to_string(h.descriptor_dim) +
                                " is out of range");
    if (h.count > (size - min_size) / MinPlaceBytes(h.descriptor_dim, h.version))
        return Status::BadInput(where + "header claims " + std::to_string(h.count) +
                                " places, more than the file can hold");

    // The checksum first, then the places, each pass streamed through one buffer: nothing is
    // parsed from a damaged file, and a map of a million places (3 GB) is never held whole.
    uint32_t stored_crc = 0;
    if (Status s = file.ReadExact(size - 4, &stored_crc, 4); !s.ok()) return s;
    const Result<uint32_t> crc_or = FileCrc32c(file, size - 4);
    if (!crc_or.ok()) return crc_or.status();
    const uint32_t crc = *crc_or;
    if (crc != stored_crc)
        return Status::BadInput(where + "checksum mismatch (file is corrupted): stored " +
                                std::to_string(stored_crc) + ", computed " + std::to_string(crc));
    if (expected_dim > 0 && static_cast<int>(h.descriptor_dim) != expected_dim)
        return Status::BadInput(where + "descriptor dimension " + std::to_string(h.descriptor_dim) +
                                ", the model produces " + std::to_string(expected_dim) +
                                " (map built with another model?)");

    PlaceMap map;
    map.descriptor_dim = static_cast<int>(h.descriptor_dim);
    map.created_unix_s = h.created_unix_s;
    FileReader in(file, sizeof(h), size - 4);
    map.model_fingerprint = in.String();
    map.format_version = h.version;
    if (h.version >= 2)
        if (Status s = ReadWindow(in, map.geometry_window, h.version, where); !s.ok()) return s;
    map.places.resize(h.count);
    for (size_t i = 0; i < map.places.size(); ++i) {
        Place& p = map.places[i];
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
        if (h.version >= 2) {
            const auto n = in.Pod<uint32_t>();
            if (n > kMaxPlaceGeometryBytes)
                return Status::BadInput(where + "place " + std::to_string(i) + " declares " +
                                        std::to_string(n) + " bytes of geometry, more than " +
                                        std::to_string(kMaxPlaceGeometryBytes));
            if (n > 0 && map.geometry_window.rows == 0)
                return Status::BadInput(where + "place " + std::to_string(i) +
                                        " has geometry but the map has no geometry window");
            p.geometry.resize(n);
            in.Bytes(p.geometry.data(), n);
        }
        if (in.failed()) break;
        // The checksum only proves the bytes are what the writer wrote; a writer that did not
        // validate (an older build, another tool) could still have stored NaN or a bad pose.
        if (Status v = ValidatePlace(p, map.descriptor_dim, i); !v.ok())
            return Status::BadInput(where + v.message());
    }
    if (!in.io_status().ok()) return in.io_status();
    if (in.failed() || in.pos() != size - sizeof(h) - 4)
        return Status::BadInput(where + "place records do not match the header's count " +
                                std::to_string(h.count));
    return map;
}

}  // namespace

Status ValidatePlace(const Place& p, int dim, size_t index) {
    const std::string what = "place " + std::to_string(index);
    if (p.geometry.size() > kMaxPlaceGeometryBytes)
        return Status::BadInput(what + " has " + std::to_string(p.geometry.size()) +
                                " bytes of geometry, more than " +
                                std::to_string(kMaxPlaceGeometryBytes));
    if (p.descriptor.size() != static_cast<size_t>(std::max(dim, 0)))
        return Status::BadInput(what + " has a " + std::to_string(p.descriptor.size()) +
                                "-D descriptor, map is " + std::to_string(dim) + "-D");
    for (size_t j = 0; j < p.descriptor.size(); ++j)
        if (!std::isfinite(p.descriptor[j]))
            return Status::BadInput(what + " has a non-finite descriptor value (element " +
                                    std::to_string(j) + ")");
    const Eigen::Matrix4d& m = p.T_world_lidar.matrix();
    if (!m.allFinite()) return Status::BadInput(what + " has a non-finite pose");
    if (m(3, 0) != 0.0 || m(3, 1) != 0.0 || m(3, 2) != 0.0 || m(3, 3) != 1.0)
        return Status::BadInput(what + ": the pose's bottom row is not 0 0 0 1");
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (off > kPoseOrthonormalTolerance)
        return Status::BadInput(what +
                                ": the pose's rotation is not orthonormal (max |R^T R - I| = " +
                                std::to_string(off) + ")");
    const double det = R.determinant();
    if (std::abs(det - 1.0) > kPoseOrthonormalTolerance)
        return Status::BadInput(what + ": the pose's rotation has determinant " +
                                std::to_string(det) + ", not +1");
    return Status::Ok();
}

Status SavePlaceMap(const PlaceMap& map, const std::string& path) {
    return SavePlaceMap(
        map, map.places.size(), [&](size_t i) -> const Place& { return map.places[i]; }, path);
}

Status SavePlaceMap(const PlaceMapInfo& map, size_t count, const PlaceAt& place_at,
                    const std::string& path) {
    if (map.descriptor_dim <= 0 || map.descriptor_dim > kMaxDim)
        return Status::BadInput("descriptor dimension " + std::to_string(map.descriptor_dim) +
                                " is out of range 1.." + std::to_string(kMaxDim));
    const GeometryWindow& w = map.geometry_window;
    if (w.rows < 0 || w.rows > 0xFFFF || w.cols < 0 || w.cols > 0xFFFF ||
        (w.rows > 0 && !(w.cell_size_m > 0 && w.max_height_m > w.min_height_m)))
        return Status::BadInput("map geometry window is not valid");
    uint64_t size =
        sizeof(FixedHeader) + 2 + map.model_fingerprint.size() + kWindowBytes + sizeof(uint32_t);
    for (size_t i = 0; i < count; ++i) {
        const Place& p = place_at(i);
        if (Status v = ValidatePlace(p, map.descriptor_dim, i); !v.ok()) return v;
        if (!p.geometry.empty() && w.rows == 0)
            return Status::BadInput("place " + std::to_string(i) +
                                    " has geometry but the map has no geometry window");
        if (p.run.size() > 0xFFFF || p.condition.size() > 0xFFFF)
            return Status::BadInput("place " + std::to_string(i) +
                                    ": run or condition name too long");
        size += PlaceBytes(p, map.descriptor_dim);
    }
    FixedHeader h{};
    std::memcpy(h.magic, kMagic, sizeof(kMagic));
    h.version = kPlaceMapFormatVersion;
    h.descriptor_dim = static_cast<uint32_t>(map.descriptor_dim);
    h.count = count;
    h.created_unix_s = map.created_unix_s;
    h.file_size = size;

    AtomicFileWriter out;
    Status s = out.Open(path);
    if (s.ok()) s = WritePod(out, h);
    if (s.ok()) s = WriteString(out, map.model_fingerprint);
    if (s.ok()) s = WriteWindow(out, w);
    for (size_t i = 0; s.ok() && i < count; ++i) s = WritePlace(out, place_at(i));
    if (s.ok() && out.bytes_written() + sizeof(uint32_t) != size)
        s = Status::Internal("map writer size mismatch");
    if (s.ok()) s = WritePod(out, out.crc());
    if (s.ok()) s = out.Commit();
    return s;
}

Result<PlaceMap> LoadPlaceMap(const std::string& path) {
    return LoadPlaceMap(path, 0, kDefaultMaxMapBytes);
}

Result<PlaceMap> LoadPlaceMap(const std::string& path, int expected_dim) {
    return LoadPlaceMap(path, expected_dim, kDefaultMaxMapBytes);
}

Result<PlaceMap> LoadPlaceMap(const std::string& path, int expected_dim, uint64_t max_bytes) {
    // The places need about the file's size (it is streamed); running out is a status.
    try {
        return ReadMapFile(path, expected_dim, max_bytes);
    } catch (const std::bad_alloc&) {
        return Status::BadInput("map " + path + ": not enough memory to load it");
    } catch (const std::length_error&) {
        return Status::BadInput("map " + path + ": too large to hold in memory");
    }
}

}  // namespace coral
