#pragma once
// The oneDNN engine, stream and scratchpad the network's primitives share (OnednnConv,
// OnednnLinear, OnednnMatmul). Internal to common/net/onednn.
#include <cstddef>
#include <dnnl.hpp>

namespace coral::net {

dnnl::engine& OnednnEngine();
// A stream per thread: the server's workers run the network concurrently.
dnnl::stream& OnednnThreadStream();
// The scratchpad of this thread's calls (oneDNN's user mode): one call at a time per thread, so
// one buffer per thread, grown to the largest asked for. A fresh buffer per call was slower on
// large maps (paper preset, batch 8: page faults on every call).
void* OnednnThreadScratch(size_t bytes);
// The same for this thread's quantized copy of an int8 call's input, beside its scratchpad.
void* OnednnThreadQuantized(size_t bytes);

}  // namespace coral::net
