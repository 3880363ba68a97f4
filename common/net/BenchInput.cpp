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

}  // namespace coral::net
