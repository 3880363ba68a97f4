#include "common/net/CameraFeatures.hpp"

#include "common/net/Preprocess.hpp"

namespace coral::net {

torch::Tensor EncodeFrame(CoralVladImpl& net, const cv::Mat& frame_bgr) {
    if (frame_bgr.empty()) return {};
    const cv::Mat rgb = PrepareImage(frame_bgr, net.config);
    return net.visual(net.ToStream(ImageTensor({&rgb}, net.config)));
}

bool ShareFits(const CameraFeatures* c, const void* model, const PlaceObservation& observation) {
    const cv::Mat& frame = observation.image;
    return c && c->model == model && c->visual.defined() && !frame.empty() &&
           c->frame.data == frame.data && c->frame.size() == frame.size() &&
           c->frame.type() == frame.type();
}

std::vector<const CameraFeatures*> FittingShares(
    const void* model, const std::vector<const PlaceObservation*>& batch,
    const std::vector<std::shared_ptr<const CameraFeatures>>& cameras) {
    std::vector<const CameraFeatures*> fitting(batch.size(), nullptr);
    for (size_t i = 0; i < batch.size() && i < cameras.size(); ++i)
        if (ShareFits(cameras[i].get(), model, *batch[i])) fitting[i] = cameras[i].get();
    return fitting;
}

torch::Tensor VisualWithAhead(CoralVladImpl& net, const NetInput& in,
                              const std::vector<const CameraFeatures*>& fitting) {
    const size_t n = fitting.size();
    std::vector<torch::Tensor> parts(n);
    std::vector<int64_t> missing;
    for (size_t i = 0; i < n; ++i) {
        if (fitting[i])
            parts[i] = fitting[i]->visual;
        else
            missing.push_back(static_cast<int64_t>(i));
    }
    if (missing.size() == n) return {};
    if (!missing.empty()) {
        const torch::Tensor rest = net.visual(
            net.ToStream(in.image.index_select(0, torch::tensor(missing, torch::kLong))));
        for (size_t j = 0; j < missing.size(); ++j)
            parts[missing[j]] = rest.narrow(0, static_cast<int64_t>(j), 1);
    }
    if (n == 1) return parts[0];
    torch::Tensor all = torch::cat(parts, 0);
    return net.streams.channels_last ? all.contiguous(torch::MemoryFormat::ChannelsLast)
                                     : all.contiguous();
}

}  // namespace coral::net
