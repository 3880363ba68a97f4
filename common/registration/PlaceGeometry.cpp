#include "common/registration/PlaceGeometry.hpp"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>

namespace coral {

GeometryWindow WindowOf(const ElevationImageConfig& c, GeometrySampling sampling) {
    return {c.rows, c.cols, c.cell_size_m, c.forward, c.min_height_m, c.max_height_m, sampling};
}

const ElevationImage* ImageForSampling(const PlaceObservation& o, GeometrySampling sampling) {
    const ElevationImage& image = sampling == GeometrySampling::kMean ? o.geometry : o.elevation;
    return image.grey.empty() ? nullptr : &image;
}

ElevationImageConfig ConfigOf(const GeometryWindow& w) {
    ElevationImageConfig c;
    c.rows = w.rows;
    c.cols = w.cols;
    c.cell_size_m = w.cell_size_m;
    c.forward = w.forward;
    c.min_height_m = w.min_height_m;
    c.max_height_m = w.max_height_m;
    return c;
}

Result<std::vector<uint8_t>> EncodePlaceGeometry(const ElevationImage& image) {
    const cv::Mat& g = image.grey;
    if (g.empty() || g.type() != CV_8UC1 || g.rows != image.config.rows ||
        g.cols != image.config.cols)
        return Status::BadInput("place geometry needs the grey elevation image of the window");
    std::vector<uint8_t> out;
    try {
        if (!cv::imencode(".png", g, out, {cv::IMWRITE_PNG_COMPRESSION, 6}))
            return Status::Internal("PNG encoding of the place geometry failed");
    } catch (const cv::Exception& e) {
        return Status::Internal(std::string("PNG encoding of the place geometry: ") + e.what());
    }
    return out;
}

Result<ElevationImage> DecodePlaceGeometry(const std::vector<uint8_t>& bytes,
                                           const GeometryWindow& window,
                                           const Eigen::Isometry3d& T_world_lidar) {
    if (bytes.empty()) return Status::NotFound("the place has no stored geometry");
    if (window.rows <= 0 || window.cols <= 0)
        return Status::BadInput("the map has no geometry window");
    // The PNG header's size first, so that a crafted file cannot make the decoder allocate more.
    static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (bytes.size() < 24 || !std::equal(kPng, kPng + 8, bytes.begin()))
        return Status::BadInput("place geometry is not a PNG");
    auto be32 = [&bytes](size_t at) {
        return (uint32_t{bytes[at]} << 24) | (uint32_t{bytes[at + 1]} << 16) |
               (uint32_t{bytes[at + 2]} << 8) | uint32_t{bytes[at + 3]};
    };
    if (be32(16) != static_cast<uint32_t>(window.cols) ||
        be32(20) != static_cast<uint32_t>(window.rows))
        return Status::BadInput("place geometry is a " + std::to_string(be32(16)) + " x " +
                                std::to_string(be32(20)) + " image, the map's window is " +
                                std::to_string(window.cols) + " x " + std::to_string(window.rows));
    cv::Mat grey;
    try {
        grey = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        return Status::BadInput(std::string("place geometry is not a PNG: ") + e.what());
    }
    if (grey.empty() || grey.type() != CV_8UC1 || grey.rows != window.rows ||
        grey.cols != window.cols)
        return Status::BadInput("place geometry is not an 8-bit " + std::to_string(window.rows) +
                                " x " + std::to_string(window.cols) + " image");
    ElevationImage e;
    e.config = ConfigOf(window);
    e.grey = grey;
    e.valid = grey > 0;
    const std::array<float, 256> height_of = e.config.GreyToHeightTable();  // 0: NaN
    e.height_m.create(grey.rows, grey.cols, CV_32F);
    for (int r = 0; r < grey.rows; ++r) {
        const uint8_t* g = grey.ptr<uint8_t>(r);
        float* h = e.height_m.ptr<float>(r);
        for (int c = 0; c < grey.cols; ++c) h[c] = height_of[g[c]];
    }
    e.T_lidar_window = T_world_lidar.inverse() * HeadingFrame(T_world_lidar);
    return e;
}

}  // namespace coral
