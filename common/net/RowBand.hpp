#pragma once
// Rows [begin, end) of a feature map: the rows of the visual stream's output that the projection
// layer reads (TappedRows, BevGather.hpp), which its last convolution computes alone
// (OnednnConv::RunRows).
#include <cstdint>

namespace coral::net {

struct RowBand {
    int64_t begin = 0, end = 0;
};

}  // namespace coral::net
