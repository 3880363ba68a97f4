#include "common/net/Preprocess.hpp"

#include <opencv2/imgproc.hpp>

#include "common/net/CoralVlad.hpp"

namespace coral {

cv::Mat PrepareImage(const cv::Mat& image_bgr, const NetConfig& c) {
    // Already at the input size when the observation builder downscaled it on arrival.
    const cv::Size size(c.image_width, c.image_height);
    cv::Mat resized = image_bgr, rgb;
    if (image_bgr.size() != size) cv::resize(image_bgr, resized, size, 0, 0, cv::INTER_AREA);
    cv::cvtColor(resized, rgb, cv::COLOR_BGR2RGB);
    return rgb;
}

Result<PreparedSample> Prepare(const PlaceObservation& obs, const NetConfig& c) {
    const int rows = c.elevation_rows, cols = c.elevation_cols;
    const cv::Mat& grey = obs.elevation.grey;
    if (grey.empty() || grey.type() != CV_8UC1 || grey.rows != rows || grey.cols != cols)
        return Status::BadInput("elevation image must be " + std::to_string(rows) + "x" +
                                std::to_string(cols) + " CV_8UC1 for this model, got " +
                                std::to_string(grey.rows) + "x" + std::to_string(grey.cols));
    PreparedSample s;
    s.elevation = grey.clone();
    const size_t cells = static_cast<size_t>(rows) * cols;
    const bool has_image = !obs.image.empty();
    if (has_image) {
        if (obs.image.type() != CV_8UC3)
            return Status::BadInput("camera image must be BGR8 (CV_8UC3)");
        const ProjectionGrid& p = obs.projection;
        if (p.rows != rows || p.cols != cols || p.grid_xy.size() != 2 * cells ||
            p.mask.size() != cells)
            return Status::BadInput("projection grid must be " + std::to_string(rows) + "x" +
                                    std::to_string(cols) + " with " + std::to_string(2 * cells) +
                                    " coordinates and " + std::to_string(cells) + " mask values");
        s.image_rgb = PrepareImage(obs.image, c);
        s.grid_xy = p.grid_xy;
        s.mask = p.mask;
    } else {
        // No camera: a black image that no cell samples from.
        s.image_rgb = cv::Mat::zeros(c.image_height, c.image_width, CV_8UC3);
        s.grid_xy.assign(2 * cells, 0.f);
        s.mask.assign(cells, 0);
    }
    return s;
}

namespace net {

torch::Tensor ImageTensor(const std::vector<const cv::Mat*>& rgb, const NetConfig& c) {
    const int64_t b = static_cast<int64_t>(rgb.size()), h = c.image_height, w = c.image_width;
    torch::Tensor image = torch::empty({b, h, w, 3}, torch::kUInt8);
    for (int64_t i = 0; i < b; ++i) {
        cv::Mat img = rgb[i]->isContinuous() ? *rgb[i] : rgb[i]->clone();
        std::memcpy(image[i].data_ptr(), img.data, static_cast<size_t>(h * w * 3));
    }
    torch::Tensor mean = torch::tensor(c.image_mean).view({1, 3, 1, 1});
    torch::Tensor stdv = torch::tensor(c.image_std).view({1, 3, 1, 1});
    return (((image.permute({0, 3, 1, 2}).to(torch::kFloat) / 255.0) - mean) / stdv).contiguous();
}

NetInput ToTensors(const std::vector<const PreparedSample*>& batch, const NetConfig& c,
                   bool images) {
    const int64_t b = static_cast<int64_t>(batch.size());
    const int64_t r = c.elevation_rows, cc = c.elevation_cols;
    NetInput in;
    torch::Tensor elevation = torch::empty({b, 1, r, cc}, torch::kUInt8);
    in.grid = torch::empty({b, r, cc, 2}, torch::kFloat);
    torch::Tensor mask = torch::empty({b, 1, r, cc}, torch::kUInt8);
    for (int64_t i = 0; i < b; ++i) {
        const PreparedSample& s = *batch[i];
        cv::Mat ele = s.elevation.isContinuous() ? s.elevation : s.elevation.clone();
        std::memcpy(elevation[i].data_ptr(), ele.data, static_cast<size_t>(r * cc));
        std::memcpy(in.grid[i].data_ptr(), s.grid_xy.data(), s.grid_xy.size() * sizeof(float));
        std::memcpy(mask[i].data_ptr(), s.mask.data(), s.mask.size());
    }
    if (images) {
        std::vector<const cv::Mat*> rgb;
        for (const PreparedSample* s : batch) rgb.push_back(&s->image_rgb);
        in.image = ImageTensor(rgb, c);
    }
    in.elevation = elevation.to(torch::kFloat) / 255.0;
    in.mask = mask.to(torch::kFloat);
    return in;
}

}  // namespace net
}  // namespace coral
