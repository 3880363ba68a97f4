#pragma once
// The camera's share of a descriptor made ahead of the rest (issue 15): the visual stream's output
// for one frame, kept with the frame it came from so that Embed uses it only for an observation
// that carries that very frame. The server makes it while a request waits for its robot's scan
// (the frame is usually there first), which takes the visual stream off the query's path.
#include <torch/torch.h>

#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "common/elevation/Observation.hpp"
#include "common/net/CoralVlad.hpp"

namespace coral {

struct CameraFeatures {
    const void* model = nullptr;  // the network that made it (features of another do not fit)
    cv::Mat frame;                // the frame as the observation carries it (holds its buffer)
    torch::Tensor visual;         // [1, C, H, W] in the streams' format
};

namespace net {

// The visual stream on one frame, through the same preprocessing as Embed (Prepare's resize and
// colour order, ToTensors' normalisation). Undefined tensor for an empty frame.
torch::Tensor EncodeFrame(CoralVladImpl& net, const cv::Mat& frame_bgr);

// Whether `share` (may be null) was made by `model` from the very frame `observation` carries.
bool ShareFits(const CameraFeatures* share, const void* model, const PlaceObservation& observation);

// For each observation of a batch its made-ahead share where one fits (ShareFits), else null.
std::vector<const CameraFeatures*> FittingShares(
    const void* model, const std::vector<const PlaceObservation*>& batch,
    const std::vector<std::shared_ptr<const CameraFeatures>>& cameras);

// The visual stream's output for a batch with inputs `in` (ToTensors) and its FittingShares:
// the fitting shares as they are, the rest computed here in one sub-batch from in.image (which
// may be undefined when every share fits); undefined when none fits (the caller runs the stream
// as usual).
torch::Tensor VisualWithAhead(CoralVladImpl& net, const NetInput& in,
                              const std::vector<const CameraFeatures*>& fitting);

}  // namespace net
}  // namespace coral
