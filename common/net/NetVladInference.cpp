#include "common/net/NetVladInference.hpp"

#include <algorithm>
#include <cmath>

#include "common/core/CpuClones.hpp"
#include "common/net/Layers.hpp"
#include "common/net/onednn/OnednnMatmul.hpp"

namespace coral::net {
namespace {

constexpr float kEps = 1e-12f;  // F::normalize's default

// out[d][n] = x[d][n] / max(|x[:, n]|, eps): each location's descriptor of `dim` values (the
// columns of a dim x n map) to unit length, as F::normalize(x, dim=1).
__attribute__((noinline)) CORAL_CPU_CLONES void NormaliseColumns(const float* x, int64_t dim,
                                                                 int64_t n, float* norm,
                                                                 float* out) {
    for (int64_t j = 0; j < n; ++j) norm[j] = 0.f;
    for (int64_t d = 0; d < dim; ++d)
        for (int64_t j = 0; j < n; ++j) norm[j] += x[d * n + j] * x[d * n + j];
    for (int64_t j = 0; j < n; ++j) norm[j] = std::max(std::sqrt(norm[j]), kEps);
    for (int64_t d = 0; d < dim; ++d)
        for (int64_t j = 0; j < n; ++j) out[d * n + j] = x[d * n + j] / norm[j];
}

// out = the K x D residuals vlad[k] - centroid[k] * mass[k], each row to unit length, then the
// whole to unit length.
__attribute__((noinline)) CORAL_CPU_CLONES void FinishVlad(const float* vlad,
                                                           const float* centroids,
                                                           const float* mass, int64_t clusters,
                                                           int64_t dim, float* out) {
    float total = 0.f;
    for (int64_t k = 0; k < clusters; ++k) {
        float* o = out + k * dim;
        float sq = 0.f;
        for (int64_t d = 0; d < dim; ++d) {
            o[d] = vlad[k * dim + d] - centroids[k * dim + d] * mass[k];
            sq += o[d] * o[d];
        }
        const float norm = std::max(std::sqrt(sq), kEps);
        float unit = 0.f;
        for (int64_t d = 0; d < dim; ++d) {
            o[d] /= norm;
            unit += o[d] * o[d];
        }
        total += unit;
    }
    const float norm = std::max(std::sqrt(total), kEps);
    for (int64_t i = 0; i < clusters * dim; ++i) out[i] /= norm;
}

// out[j][d] = x[j][d] / max(|x[j]|, eps): each of n locations' `dim` values (the rows of an
// n x dim map, NHWC) to unit length.
__attribute__((noinline)) CORAL_CPU_CLONES void NormaliseRows(const float* x, int64_t dim,
                                                              int64_t n, float* out) {
    for (int64_t j = 0; j < n; ++j) {
        const float* row = x + j * dim;
        float sq = 0.f;
        for (int64_t d = 0; d < dim; ++d) sq += row[d] * row[d];
        const float norm = std::max(std::sqrt(sq), kEps);
        for (int64_t d = 0; d < dim; ++d) out[j * dim + d] = row[d] / norm;
    }
}

// One sample's VLAD into out (K * D values) from its unit local descriptors as the rows of
// `rows` [N, D] (any strides: NCHW's columns are a transposed view): soft assignment, the
// residual sums and FinishVlad. The products on oneDNN (libtorch's threads), else libtorch's
// (OpenBLAS).
void Aggregate(const NetVladImpl& vlad, const torch::Tensor& weight, const torch::Tensor& centroids,
               const torch::Tensor& rows, float* out) {
    torch::Tensor logits = OnednnMatmul(rows, weight.t(), vlad.assign->bias);  // [N, K]
    if (!logits.defined()) logits = torch::addmm(vlad.assign->bias, rows, weight.t());
    const torch::Tensor soft = torch::softmax(logits, 1);
    torch::Tensor sums = OnednnMatmul(soft.t(), rows);  // [K, D]
    if (!sums.defined()) sums = torch::mm(soft.t(), rows).contiguous();
    const torch::Tensor mass = soft.sum(0).contiguous();  // [K]
    FinishVlad(sums.data_ptr<float>(), centroids.data_ptr<float>(), mass.data_ptr<float>(),
               vlad.clusters, vlad.dim, out);
}

}  // namespace

torch::Tensor NetVladInference(const NetVladImpl& vlad, const torch::Tensor& input) {
    TORCH_CHECK(input.dim() == 4 && input.size(1) == vlad.dim,
                "NetVladInference: input must be [B, ", vlad.dim, ", H, W]");
    const int64_t batch = input.size(0), dim = vlad.dim, clusters = vlad.clusters;
    const int64_t n = input.size(2) * input.size(3);
    const torch::Tensor weight = vlad.assign->weight.view({clusters, dim});
    const torch::Tensor centroids = vlad.centroids.contiguous();
    torch::Tensor out = torch::empty({batch, clusters * dim});
    const torch::Tensor in = input.to(torch::kFloat);
    if (in.is_contiguous(torch::MemoryFormat::ChannelsLast) && dim > 1) {
        // NHWC (the low-precision streams): each location's values are a row, no transposition.
        const torch::Tensor x = in.permute({0, 2, 3, 1}).reshape({batch, n, dim});  // a view
        torch::Tensor unit = torch::empty({n, dim});
        for (int64_t b = 0; b < batch; ++b) {
            NormaliseRows(x[b].data_ptr<float>(), dim, n, unit.data_ptr<float>());
            Aggregate(vlad, weight, centroids, unit, out[b].data_ptr<float>());
        }
        return out;
    }
    const torch::Tensor x = in.contiguous().view({batch, dim, n});
    torch::Tensor unit = torch::empty({dim, n}), norm = torch::empty({n});
    for (int64_t b = 0; b < batch; ++b) {
        NormaliseColumns(x[b].data_ptr<float>(), dim, n, norm.data_ptr<float>(),
                         unit.data_ptr<float>());
        Aggregate(vlad, weight, centroids, unit.t(), out[b].data_ptr<float>());
    }
    return out;
}

}  // namespace coral::net
