#include "common/net/BenchInput.hpp"

namespace coral::net {

NetInput RandomInput(const NetConfig& c, int64_t batch, uint64_t seed) {
    torch::Generator gen = at::detail::createCPUGenerator(seed);
    NetInput in;
    in.image = torch::randn({batch, 3, c.image_height, c.image_width}, gen);
    in.elevation = torch::rand({batch, 1, c.elevation_rows, c.elevation_cols}, gen);
    in.grid = torch::rand({batch, c.elevation_rows, c.elevation_cols, 2}, gen) * 2.0 - 1.0;
    in.mask =
        (torch::rand({batch, 1, c.elevation_rows, c.elevation_cols}, gen) < 0.6).to(torch::kFloat);
    return in;
}

NetInput CameraBandInput(const NetConfig& c, int64_t batch, uint64_t seed, float y_top) {
    NetInput in = RandomInput(c, batch, seed);
    torch::Generator gen = at::detail::createCPUGenerator(seed + 1);
    in.grid.select(3, 1).copy_(
        torch::rand({batch, c.elevation_rows, c.elevation_cols}, gen) * (1.f - y_top) + y_top);
    return in;
}

}  // namespace coral::net
