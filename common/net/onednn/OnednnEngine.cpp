#include "common/net/onednn/OnednnEngine.hpp"

#include <cstdint>
#include <vector>

namespace coral::net {

dnnl::engine& OnednnEngine() {
    static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
    return engine;
}

dnnl::stream& OnednnThreadStream() {
    thread_local dnnl::stream stream(OnednnEngine());
    return stream;
}

namespace {

// A buffer of this thread's, grown to the largest asked for.
void* Grown(std::vector<uint8_t>& buffer, size_t bytes) {
    if (buffer.size() < bytes) buffer.resize(bytes);
    return buffer.data();
}

}  // namespace

void* OnednnThreadScratch(size_t bytes) {
    thread_local std::vector<uint8_t> buffer;
    return Grown(buffer, bytes);
}

void* OnednnThreadQuantized(size_t bytes) {
    thread_local std::vector<uint8_t> buffer;
    return Grown(buffer, bytes);
}

}  // namespace coral::net
