#pragma once
// Little-endian fixed-size fields and length-prefixed strings for the map and index files.
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include "common/core/AtomicFile.hpp"

namespace coral {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "map files are little-endian");

template <typename T>
Status WritePod(AtomicFileWriter& out, const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    return out.Write(&value, sizeof(T));
}

inline Status WriteString(AtomicFileWriter& out, const std::string& s) {
    if (s.size() > 0xFFFF)
        return Status::BadInput("string longer than 65535 bytes: " + s.substr(0, 40));
    Status st = WritePod(out, static_cast<uint16_t>(s.size()));
    return st.ok() ? out.Write(s.data(), s.size()) : st;
}

// Bounds-checked cursor over a byte buffer; a read past the end sets failed().
class ByteReader {
  public:
    ByteReader(const char* data, size_t size) : data_(data), size_(size) {}

    template <typename T>
    T Pod() {
        T value{};
        Bytes(&value, sizeof(T));
        return value;
    }
    void Bytes(void* dst, size_t n) {
        if (failed_ || n > size_ - pos_) {
            failed_ = true;
            return;
        }
        if (n == 0) return;  // dst may be null (an empty vector's data()): memcpy forbids it
        std::memcpy(dst, data_ + pos_, n);
        pos_ += n;
    }
    std::string String() {
        const auto n = Pod<uint16_t>();
        if (failed_ || n > size_ - pos_) {
            failed_ = true;
            return {};
        }
        std::string s(data_ + pos_, n);
        pos_ += n;
        return s;
    }
    bool failed() const { return failed_; }
    size_t pos() const { return pos_; }

  private:
    const char* data_;
    size_t size_;
    size_t pos_ = 0;
    bool failed_ = false;
};

}  // namespace coral
