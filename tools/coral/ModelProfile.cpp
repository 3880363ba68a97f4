#include "tools/coral/ModelProfile.hpp"

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

namespace coral::tools {

Repeated RepeatFor(const std::function<void()>& fn, double seconds, int warmups, double idle_ms) {
    using Clock = std::chrono::steady_clock;
    for (int i = 0; i < warmups; ++i) fn();
    Repeated r;
    const auto begin = Clock::now();
    double timed = 0.0;  // seconds inside fn; with idle runs, `seconds` counts the sleeps too
    std::vector<double> each;
    auto elapsed = [&] {
        return idle_ms > 0 ? std::chrono::duration<double>(Clock::now() - begin).count() : timed;
    };
    while (r.runs < 3 || elapsed() < seconds) {
        if (idle_ms > 0)
            std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(idle_ms));
        const auto start = Clock::now();
        fn();
        const double run = std::chrono::duration<double>(Clock::now() - start).count();
        timed += run;
        each.push_back(1000.0 * run);
        ++r.runs;
    }
    r.ms = 1000.0 * timed / r.runs;
    std::sort(each.begin(), each.end());
    r.median_ms = each[each.size() / 2];
    r.p10_ms = each[each.size() / 10];
    return r;
}

std::vector<StageTime> ProfileStages(net::CoralVladImpl& net, const net::NetInput& in,
                                     double seconds, double idle_ms) {
    auto TimeMs = [&](const std::function<void()>& fn, double stage_seconds) {
        return RepeatFor(fn, stage_seconds, 1, idle_ms).ms;
    };
    std::vector<StageTime> out;
    torch::Tensor visual;
    if (net.visual) {
        // In the streams' format (Features casts the image on entry; Project takes the output as
        // is).
        const torch::Tensor image = net.ToStream(in.image);
        const net::RowsRead rows_read = net.VisualRowsRead(in);  // as Features
        visual = net.visual->forward(image, rows_read);
        out.push_back(
            {"visual stream", TimeMs([&] { net.visual->forward(image, rows_read); }, seconds)});
    }
    if (net.visual && net.structural) {
        if (net.UsesBevPyramid(visual, in))  // the projection with the fused groups' pooling
            out.push_back({"projection and pooling (BevPyramid)",
                           TimeMs([&] { net.MakeBevPyramid(visual, in); }, seconds)});
        else
            out.push_back({"projection", TimeMs([&] { net.Project(visual, in); }, seconds)});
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
                                        net.Mlp(pooled),
                                        torch::nn::functional::NormalizeFuncOptions().dim(1));
                                },
                                seconds)});
    return out;
}

}  // namespace coral::tools
