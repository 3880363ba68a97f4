// DescriptorModel on libtorch: preprocessing (Preprocess.hpp) and one batched forward pass.
#include <torch/torch.h>

#include <algorithm>

#include "common/core/Blas.hpp"
#include "common/net/BenchInput.hpp"
#include "common/net/CameraFeatures.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/ModelFile.hpp"
#include "common/net/NetYaml.hpp"
#include "common/net/Precision.hpp"
#include "common/net/Preprocess.hpp"

namespace coral {
namespace {

class TorchDescriptorModel final : public DescriptorModel {
  public:
    TorchDescriptorModel(net::CoralVlad net, ModelInfo info)
        : net_(std::move(net)), info_(std::move(info)) {
        net_->eval();
        net::FoldBatchNorms(*net_);  // inference only: one convolution per ConvBn
    }
    // Before the model is shared: converts the folded weights once and measures the agreement.
    Status SetPrecision(const std::string& precision) {
        // NHWC at both precisions: fp32 too runs 0.75x the time of NCHW (lite, batch 1) and a
        // little faster on the paper preset (bench/README.md).
        if (Status s = net::SetPrecision(*net_, precision, /*channels_last=*/true); !s.ok())
            return s;
        info_.precision = precision;
        try {
            info_.precision_cosine = net::PrecisionAgreement(*net_);
        } catch (const std::exception& e) {
            return Status::Internal("model precision " + precision +
                                    ": network forward failed: " + e.what());
        }
        return Status::Ok();
    }
    const ModelInfo& info() const override { return info_; }

    Status WarmUp(int max_batch) {
        try {
            c10::InferenceMode guard;
            for (int b = 1; b <= max_batch; ++b)
                net_->forward(net::RandomInput(net_->config, b, /*seed=*/b));
            // A camera's projection reads a band of the visual map's rows, whose convolution has
            // primitives of its own (sampled_rows; a batch runs them sample by sample): the
            // bands from the bottom of the image up to every eighth of its height. Fused
            // variants only: elsewhere nothing projects.
            if (max_batch > 0 && net_->visual && net_->structural)
                for (int eighth = 1; eighth < 8; ++eighth)
                    net_->forward(net::CameraBandInput(net_->config, 1, /*seed=*/100 + eighth,
                                                       1.f - eighth / 4.f));
        } catch (const std::exception& e) {
            return Status::Internal(std::string("network forward failed: ") + e.what());
        }
        return Status::Ok();
    }

    Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch) const override {
        return Embed(batch, {});
    }

    Result<std::shared_ptr<const CameraFeatures>> EncodeCamera(
        const cv::Mat& image_bgr) const override {
        if (!UsesVision(net_->config.variant) || image_bgr.empty())
            return std::shared_ptr<const CameraFeatures>();
        if (image_bgr.type() != CV_8UC3)
            return Status::BadInput("camera image must be BGR8 (CV_8UC3)");
        try {
            c10::InferenceMode guard;
            auto features = std::make_shared<CameraFeatures>();
            features->model = this;
            features->frame = image_bgr;
            features->visual = net::EncodeFrame(*net_, image_bgr);
            return std::shared_ptr<const CameraFeatures>(std::move(features));
        } catch (const std::exception& e) {
            return Status::Internal(std::string("visual stream failed: ") + e.what());
        }
    }

    Result<std::vector<Descriptor>> Embed(
        const std::vector<const PlaceObservation*>& batch,
        const std::vector<std::shared_ptr<const CameraFeatures>>& cameras) const override {
        if (batch.empty()) return std::vector<Descriptor>{};
        std::vector<PreparedSample> prepared;
        prepared.reserve(batch.size());
        for (size_t i = 0; i < batch.size(); ++i) {
            if (!batch[i]) return Status::BadInput("observation " + std::to_string(i) + " is null");
            Result<PreparedSample> s = Prepare(*batch[i], net_->config);
            if (!s.ok())
                return Status::BadInput("observation " + std::to_string(i) + ": " +
                                        s.status().message());
            prepared.push_back(std::move(s).value());
        }
        std::vector<const PreparedSample*> ptrs;
        for (const auto& s : prepared) ptrs.push_back(&s);
        try {
            c10::InferenceMode guard;
            std::vector<const CameraFeatures*> fitting(batch.size(), nullptr);
            if (UsesVision(net_->config.variant))
                fitting = net::FittingShares(this, batch, cameras);
            // Every visual feature made ahead: the images are not normalised at all.
            const bool all_ahead =
                std::all_of(fitting.begin(), fitting.end(), [](auto* f) { return f != nullptr; });
            const net::NetInput in = net::ToTensors(ptrs, net_->config, /*images=*/!all_ahead);
            const torch::Tensor visual = net::VisualWithAhead(*net_, in, fitting);
            torch::Tensor d = net_->forward(in, visual).contiguous();
            std::vector<Descriptor> out(batch.size());
            const float* p = d.data_ptr<float>();
            for (size_t i = 0; i < out.size(); ++i)
                out[i].assign(p + i * d.size(1), p + (i + 1) * d.size(1));
            return out;
        } catch (const std::exception& e) {
            return Status::Internal(std::string("network forward failed: ") + e.what());
        }
    }

    Status Save(const std::string& path) const override {
        ModelInfo info = info_;
        return net::SaveModelFile(path, net_, info);
    }

  private:
    mutable net::CoralVlad net_;  // forward() is const in effect (eval mode, no grad)
    ModelInfo info_;
};

}  // namespace

Result<std::shared_ptr<DescriptorModel>> DescriptorModel::Load(const std::string& path) {
    return Load(path, ModelLoadOptions{});
}

namespace {
Result<std::shared_ptr<DescriptorModel>> Make(net::CoralVlad net, ModelInfo info,
                                              const ModelLoadOptions& options) {
    auto model = std::make_shared<TorchDescriptorModel>(std::move(net), std::move(info));
    if (Status s = model->SetPrecision(options.precision); !s.ok()) return s;
    if (Status s = model->WarmUp(options.warm_batches); !s.ok()) return s;
    return std::shared_ptr<DescriptorModel>(std::move(model));
}
}  // namespace

Result<std::shared_ptr<DescriptorModel>> DescriptorModel::Load(const std::string& path,
                                                               const ModelLoadOptions& options) {
    if (options.threads > 0) SetTorchThreads(options.threads);
    Result<net::LoadedModel> m = net::LoadModelFile(path);
    if (!m.ok()) return m.status();
    return Make(m->net, m->info, options);
}

Result<std::shared_ptr<DescriptorModel>> DescriptorModel::CreateUntrained(
    const std::string& preset_or_yaml, uint64_t seed) {
    return CreateUntrained(preset_or_yaml, seed, ModelLoadOptions{});
}

Result<std::shared_ptr<DescriptorModel>> DescriptorModel::CreateUntrained(
    const std::string& preset_or_yaml, uint64_t seed, const ModelLoadOptions& options) {
    Result<NetConfig> config = preset_or_yaml.find("model") != std::string::npos
                                   ? NetConfigFromYamlText(preset_or_yaml)
                                   : NetPreset(preset_or_yaml);
    if (!config.ok()) return config.status();
    torch::manual_seed(seed);
    net::CoralVlad net(config.value());
    ModelInfo info = net::MakeModelInfo(config.value());
    info.fingerprint = net::Fingerprint(net);
    info.notes = "untrained (seed " + std::to_string(seed) + ")";
    if (options.threads > 0) SetTorchThreads(options.threads);
    return Make(net, info, options);
}

void SetTorchThreads(int n) {
    if (n <= 0) return;
    at::set_num_threads(n);
    // libtorch parallelises the network itself (OpenMP, oneDNN); BLAS calls inside it then run
    // on the calling thread instead of waking a second pool for the same cores.
    SetBlasThreads(1);
}

}  // namespace coral
