#include "common/map/SyntheticRoute.hpp"

#include <cmath>
#include <random>

namespace coral {
namespace {

void Normalise(Descriptor& d) {
    double n2 = 0;
    for (float v : d) n2 += double(v) * v;
    const float inv = n2 > 0 ? static_cast<float>(1.0 / std::sqrt(n2)) : 0.f;
    for (float& v : d) v *= inv;
}

}  // namespace

std::vector<Descriptor> MakeRouteDescriptors(size_t count, const SyntheticRouteConfig& config) {
    std::mt19937 rng(config.seed);
    std::normal_distribution<float> gauss(0.f, 1.f);
    std::vector<Descriptor> out(count, Descriptor(config.dim));
    Descriptor x(config.dim);
    for (float& v : x) v = gauss(rng);
    Normalise(x);
    const float step = static_cast<float>(config.step_per_dim);
    for (size_t i = 0; i < count; ++i) {
        for (float& v : x) v += step * gauss(rng);
        Normalise(x);
        out[i] = x;
    }
    return out;
}

std::vector<Descriptor> MakeNoisyQueries(const std::vector<Descriptor>& places, size_t count,
                                         const SyntheticRouteConfig& config,
                                         std::vector<int>* source) {
    std::mt19937 rng(config.seed + 1000003u);
    std::normal_distribution<float> gauss(0.f, static_cast<float>(config.query_noise_per_dim));
    std::uniform_int_distribution<size_t> pick(0, places.empty() ? 0 : places.size() - 1);
    std::vector<Descriptor> out;
    if (places.empty()) return out;
    out.reserve(count);
    if (source) source->clear();
    for (size_t i = 0; i < count; ++i) {
        const size_t s = pick(rng);
        Descriptor q = places[s];
        for (float& v : q) v += gauss(rng);
        Normalise(q);
        out.push_back(std::move(q));
        if (source) source->push_back(static_cast<int>(s));
    }
    return out;
}

}  // namespace coral
