#pragma once
// Little-endian fixed-size fields and length-prefixed strings for the map and index files.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "common/core/AtomicFile.hpp"
#include "common/core/Checksum.hpp"
#include "common/core/InputFile.hpp"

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

// Bounds-checked cursor over bytes [begin, end) of a file, read in order through one buffer, so
// that a file of gigabytes is never held whole. A read past the end sets failed(); so does a read
// error, which io_status() then holds.
class FileReader {
  public:
    static constexpr size_t kBufferBytes = 8u << 20;

    FileReader(const InputFile& file, uint64_t begin, uint64_t end)
        : file_(file), begin_(begin), end_(end), next_(begin) {}

    template <typename T>
    T Pod() {
        T value{};
        Bytes(&value, sizeof(T));
        return value;
    }
    void Bytes(void* dst, size_t n) {
        if (failed_ || n > end_ - next_) {
            failed_ = true;
            return;
        }
        auto* out = static_cast<char*>(dst);
        while (n > 0) {
            if (at_ == buf_.size() && !Refill()) return;
            const size_t take = std::min(n, buf_.size() - at_);
            std::memcpy(out, buf_.data() + at_, take);
            at_ += take;
            next_ += take;
            out += take;
            n -= take;
        }
    }
    std::string String() {
        const auto n = Pod<uint16_t>();
        if (failed_ || n > end_ - next_) {
            failed_ = true;
            return {};
        }
        std::string s(n, '\0');
        Bytes(s.data(), n);
        return s;
    }
    bool failed() const { return failed_; }
    size_t pos() const { return static_cast<size_t>(next_ - begin_); }
    const Status& io_status() const { return io_; }

  private:
    bool Refill() {
        const size_t want = static_cast<size_t>(std::min<uint64_t>(kBufferBytes, end_ - next_));
        buf_.resize(want);
        at_ = 0;
        io_ = file_.ReadExact(next_, buf_.data(), want);
        failed_ = !io_.ok() || want == 0;
        return !failed_;
    }

    const InputFile& file_;
    uint64_t begin_, end_;
    uint64_t next_;  // file offset of the next byte handed out
    std::vector<char> buf_;
    size_t at_ = 0;  // buf_[at_] is the byte at next_
    bool failed_ = false;
    Status io_ = Status::Ok();
};

// CRC-32C of bytes [0, end) of a file, read through one buffer.
inline Result<uint32_t> FileCrc32c(const InputFile& file, uint64_t end) {
    std::vector<char> buf(static_cast<size_t>(std::min<uint64_t>(end, FileReader::kBufferBytes)));
    uint32_t crc = 0;
    for (uint64_t off = 0; off < end;) {
        const size_t n = static_cast<size_t>(std::min<uint64_t>(buf.size(), end - off));
        if (Status s = file.ReadExact(off, buf.data(), n); !s.ok()) return s;
        crc = Crc32c(buf.data(), n, crc);
        off += n;
    }
    return crc;
}

}  // namespace coral
