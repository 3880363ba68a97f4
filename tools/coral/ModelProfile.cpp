#include "tools/coral/ModelProfile.hpp"

#include <algorithm>
#include <chrono>
#include <functional>

namespace coral::tools {
namespace {

double TimeMs(const std::function<void()>& fn, double seconds) {
    using Clock = std::chrono::steady_clock;
    fn();  // warm-up
    int iters = 0;
    const auto start = Clock::now();
    double elapsed = 0.0;
    while (iters < 3 || elapsed < seconds) {
        fn();
        ++iters;
        elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    }
    return 1000.0 * elapsed / iters;
}

}  // namespace

std::vector<StageTime> ProfileStages(net::CoralVladImpl& net, const net::NetInput& in,
                                     double seconds) {
    std::vector<StageTime> out;
    torch::Tensor visual, bev;
    if (net.visual) {
        visual = net.visual->forward(in.image);
        out.push_back({"visual stream", TimeMs([&] { net.visual->forward(in.image); }, seconds)});
    }
    if (net.visual && net.structural) {
        bev = net::ProjectToBev(visual, in.grid, in.mask);
        out.push_back({"projection (grid sample)",
                       TimeMs([&] { net::ProjectToBev(visual, in.grid, in.mask); }, seconds)});
    }
    const torch::Tensor features = net.Features(in);
    if (net.structural) {
        // Features() less the stages above: the structural stream with its turned copies.
        const double all = TimeMs([&] { net.Features(in); }, seconds);
        double before = 0.0;
        for (const StageTime& s : out) before += s.ms;
        out.push_back(
            {"structural stream" +
                 std::string(net.config.structural_turns > 1 ? " (all turned copies)" : ""),
             std::max(0.0, all - before)});
    }
    const torch::Tensor pooled = net.vlad->forward(features);
    out.push_back({"NetVLAD", TimeMs([&] { net.vlad->forward(features); }, seconds)});
    out.push_back(
        {"MLP + normalise", TimeMs(
                                [&] {
                                    torch::nn::functional::normalize(
                                        net.mlp->forward(pooled),
                                        torch::nn::functional::NormalizeFuncOptions().dim(1));
                                },
                                seconds)});
    return out;
}

}  // namespace coral::tools
