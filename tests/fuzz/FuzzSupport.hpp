#pragma once
// Shared pieces of the fuzz harnesses (docs/fuzzing.md): CDR bytes to a message exactly as the
// Fast DDS reader does it, inputs written to a file for the loaders that take a path, and the
// check that turns a broken invariant into a crash libFuzzer reports.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <unistd.h>

#include "idl/dds/SafeType.hpp"

namespace coral::fuzz {

// The type support's deserialize (encapsulation header, then the XCDR1 body), as the DataReader
// calls it on every received sample (the generated PubSubType behind idl/dds/SafeType.hpp);
// false for bytes it refuses.
template <typename PubSub>
bool DeserializeCdr(const uint8_t* data, size_t size, typename PubSub::type& out) {
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
    if (size > 0) std::memcpy(payload.data, data, size);
    payload.length = static_cast<uint32_t>(size);
    dds::SafeType<PubSub> type;
    return type.deserialize(&payload, &out);
}

// The bytes a DataWriter would send for m (the seed corpus is made of these).
template <typename PubSub>
std::string SerializeCdr(typename PubSub::type& m) {
    PubSub type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
    if (!type.serialize(&m, &payload)) std::abort();
    return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

// A file of this process (in /dev/shm where it exists: no disk writes per input) that holds the
// latest input; it is removed at exit.
class ScratchFile {
  public:
    explicit ScratchFile(const char* tag) {
        const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
        path_ = std::string(dir) + "/coral-fuzz-" + std::to_string(getpid()) + "-" + tag;
    }
    ~ScratchFile() { std::remove(path_.c_str()); }
    ScratchFile(const ScratchFile&) = delete;
    ScratchFile& operator=(const ScratchFile&) = delete;

    const std::string& Write(const void* data, size_t size) const {
        std::FILE* f = std::fopen(path_.c_str(), "wb");
        if (!f || (size > 0 && std::fwrite(data, 1, size, f) != size)) std::abort();
        std::fclose(f);
        return path_;
    }
    const std::string& path() const { return path_; }

  private:
    std::string path_;
};

// An invariant of the code under test; a violation is a finding.
inline void Expect(bool condition, const char* what) {
    if (condition) return;
    std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
    std::abort();
}

}  // namespace coral::fuzz
