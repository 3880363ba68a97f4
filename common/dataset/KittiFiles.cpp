#include "common/dataset/KittiFiles.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace coral::kitti {
namespace {

std::string Where(const std::string& path, int line) {
    return path + ":" + std::to_string(line) + ": ";
}

// Parses whitespace-separated doubles; false on a token that is not a number.
bool ParseNumbers(const std::string& text, std::vector<double>& out) {
    out.clear();
    const char* p = text.c_str();
    while (true) {
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') ++p;
        if (*p == '\0') return true;
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(p, &end);
        if (end == p || errno == ERANGE) return false;
        if (*end != '\0' && *end != ' ' && *end != '\t' && *end != '\r' && *end != '\n')
            return false;
        out.push_back(v);
        p = end;
    }
}

Eigen::Isometry3d IsometryFrom12(const std::vector<double>& v) {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) R(r, c) = v[r * 4 + c];
        t(r) = v[r * 4 + 3];
    }
    // KITTI stores rotations with 6-7 significant digits: project back onto SO(3).
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    T.translation() = t;
    return T;
}

bool IsBlank(const std::string& line) {
    return line.find_first_not_of(" \t\r") == std::string::npos;
}

void Append12(std::string& out, const Matrix34d& M) {
    char buf[40];
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) {
            std::snprintf(buf, sizeof(buf), "%.9e", M(r, c));
            if (r + c > 0) out += ' ';
            out += buf;
        }
    }
}

Status WriteText(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) return Status::BadInput(path + ": cannot open for writing");
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!f) return Status::Internal(path + ": write failed");
    return Status::Ok();
}

}  // namespace

Eigen::Isometry3d Calib::T_cam2_cam0() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = K().inverse() * P2.col(3);
    return T;
}

std::string FrameStem(int index) {
    char buf[16];
    std::snprintf(buf, sizeof(buf), "%06d", index);
    return buf;
}

Result<Calib> ReadCalib(const std::string& path) {
    std::ifstream f(path);
    if (!f) return Status::NotFound(path + ": cannot open calibration file");
    Calib calib;
    bool have_p2 = false, have_tr = false;
    std::string line;
    std::vector<double> v;
    for (int n = 1; std::getline(f, line); ++n) {
        if (IsBlank(line)) continue;
        const auto colon = line.find(':');
        if (colon == std::string::npos)
            return Status::BadInput(Where(path, n) + "expected 'KEY: 12 numbers'");
        const std::string key = line.substr(0, colon);
        if (key != "P2" && key != "Tr" && key != "Tr_velo_cam" && key != "Tr_velo_to_cam")
            continue;  // P0, P1, P3, Tr_imu_velo, ... are not needed
        if (!ParseNumbers(line.substr(colon + 1), v) || v.size() != 12)
            return Status::BadInput(Where(path, n) + "expected 12 numbers after '" + key + ":'");
        if (key == "P2") {
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 4; ++c) calib.P2(r, c) = v[r * 4 + c];
            if (calib.P2(0, 0) <= 0.0 || calib.P2(1, 1) <= 0.0 || calib.P2(2, 2) == 0.0)
                return Status::BadInput(Where(path, n) + "P2 has no valid focal length");
            have_p2 = true;
        } else {
            calib.T_cam0_lidar = IsometryFrom12(v);
            have_tr = true;
        }
    }
    if (!have_p2) return Status::BadInput(path + ": no 'P2:' line");
    if (!have_tr) return Status::BadInput(path + ": no 'Tr:' line");
    return calib;
}

Status WriteCalib(const std::string& path, const Eigen::Matrix3d& K, double cam2_baseline_m,
                  const Eigen::Isometry3d& T_cam0_lidar) {
    // KITTI rectified projections: P_i = K [I | b_i], b = (x, 0, 0). cam1/cam3 mimic the stereo
    // pair 0.54 m to the right; cam2 is the colour camera at +cam2_baseline_m (to the left).
    auto projection = [&K](double baseline_x) {
        Matrix34d P = Matrix34d::Zero();
        P.leftCols<3>() = K;
        P.col(3) = K * Eigen::Vector3d(baseline_x, 0.0, 0.0);
        return P;
    };
    std::string text;
    const double b[4] = {0.0, -0.54, cam2_baseline_m, cam2_baseline_m - 0.54};
    for (int i = 0; i < 4; ++i) {
        text += "P" + std::to_string(i) + ": ";
        Append12(text, projection(b[i]));
        text += "\n";
    }
    text += "Tr: ";
    Append12(text, T_cam0_lidar.matrix().topRows<3>());
    text += "\n";
    return WriteText(path, text);
}

Result<std::vector<Eigen::Isometry3d>> ReadPoses(const std::string& path) {
    std::ifstream f(path);
    if (!f) return Status::NotFound(path + ": cannot open pose file");
    std::vector<Eigen::Isometry3d> poses;
    std::string line;
    std::vector<double> v;
    for (int n = 1; std::getline(f, line); ++n) {
        if (IsBlank(line)) continue;
        if (!ParseNumbers(line, v) || v.size() != 12)
            return Status::BadInput(Where(path, n) + "expected 12 numbers (row-major 3x4 pose)");
        poses.push_back(IsometryFrom12(v));
    }
    return poses;
}

Status WritePoses(const std::string& path, const std::vector<Eigen::Isometry3d>& T_world_cam0) {
    std::string text;
    text.reserve(T_world_cam0.size() * 200);
    for (const auto& T : T_world_cam0) {
        Append12(text, T.matrix().topRows<3>());
        text += "\n";
    }
    return WriteText(path, text);
}

Result<std::vector<double>> ReadTimes(const std::string& path) {
    std::ifstream f(path);
    if (!f) return Status::NotFound(path + ": cannot open timestamp file");
    std::vector<double> times;
    std::string line;
    std::vector<double> v;
    for (int n = 1; std::getline(f, line); ++n) {
        if (IsBlank(line)) continue;
        if (!ParseNumbers(line, v) || v.size() != 1)
            return Status::BadInput(Where(path, n) + "expected one number (seconds)");
        times.push_back(v[0]);
    }
    return times;
}

Status WriteTimes(const std::string& path, const std::vector<double>& times_s) {
    std::string text;
    char buf[40];
    for (double t : times_s) {
        std::snprintf(buf, sizeof(buf), "%.6e\n", t);
        text += buf;
    }
    return WriteText(path, text);
}

Result<LidarCloud> ReadVelodyne(const std::string& path) {
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    if (!f) return Status::NotFound(path + ": cannot open point cloud");
    const std::streamsize bytes = f.tellg();
    if (bytes < 0 || bytes % 16 != 0)
        return Status::BadInput(path + ": size " + std::to_string(bytes) +
                                " bytes is not a multiple of 16 (float32 x y z intensity)");
    LidarCloud cloud(static_cast<size_t>(bytes / 16));
    f.seekg(0);
    static_assert(sizeof(LidarPoint) == 16, "KITTI point layout");
    if (!f.read(reinterpret_cast<char*>(cloud.data()), bytes))
        return Status::Internal(path + ": read failed");
    return cloud;
}

Status WriteVelodyne(const std::string& path, const LidarCloud& cloud) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) return Status::BadInput(path + ": cannot open for writing");
    f.write(reinterpret_cast<const char*>(cloud.data()),
            static_cast<std::streamsize>(cloud.size() * sizeof(LidarPoint)));
    if (!f) return Status::Internal(path + ": write failed");
    return Status::Ok();
}

Result<Eigen::Vector2i> ReadPngSize(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return Status::NotFound(path + ": cannot open image");
    unsigned char h[24];
    if (!f.read(reinterpret_cast<char*>(h), sizeof(h)))
        return Status::BadInput(path + ": too short for a PNG header");
    static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (std::memcmp(h, kSig, 8) != 0 || std::memcmp(h + 12, "IHDR", 4) != 0)
        return Status::BadInput(path + ": not a PNG file");
    auto be32 = [&h](int o) {
        return static_cast<int>((uint32_t(h[o]) << 24) | (uint32_t(h[o + 1]) << 16) |
                                (uint32_t(h[o + 2]) << 8) | uint32_t(h[o + 3]));
    };
    return Eigen::Vector2i(be32(16), be32(20));
}

}  // namespace coral::kitti
