#include "common/core/InputFile.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>
#include <stdexcept>
#include <utility>

namespace coral {
namespace {

std::string Errno() { return std::strerror(errno); }

// Resizes a buffer about to receive n bytes of path; failure to allocate is a status.
template <typename Buffer>
Status Allocate(Buffer& buffer, size_t n, const std::string& path) {
    try {
        buffer.resize(n);
    } catch (const std::bad_alloc&) {
        return Status::BadInput(path + ": not enough memory to read " + std::to_string(n) +
                                " bytes");
    } catch (const std::length_error&) {
        return Status::BadInput(path + ": cannot hold " + std::to_string(n) + " bytes in memory");
    }
    return Status::Ok();
}

}  // namespace

InputFile::InputFile(std::string path, int fd, uint64_t size)
    : path_(std::move(path)), fd_(fd), size_(size) {}

InputFile::~InputFile() { Close(); }

InputFile::InputFile(InputFile&& other) noexcept
    : path_(std::move(other.path_)), fd_(std::exchange(other.fd_, -1)), size_(other.size_) {}

InputFile& InputFile::operator=(InputFile&& other) noexcept {
    if (this != &other) {
        Close();
        path_ = std::move(other.path_);
        fd_ = std::exchange(other.fd_, -1);
        size_ = other.size_;
    }
    return *this;
}

void InputFile::Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

Result<InputFile> InputFile::Open(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT) return Status::NotFound(path + ": no such file");
        return Status::BadInput("cannot open " + path + ": " + Errno());
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size < 0) {
        ::close(fd);
        return Status::BadInput(path + " is not a regular file");
    }
    return InputFile(path, fd, static_cast<uint64_t>(st.st_size));
}

Status InputFile::CheckSize(uint64_t max_bytes) const {
    if (size_ <= max_bytes) return Status::Ok();
    return Status::BadInput(path_ + " is " + std::to_string(size_) +
                            " bytes, which exceeds the limit of " + std::to_string(max_bytes) +
                            " bytes");
}

Status InputFile::ReadExact(uint64_t offset, void* dst, size_t n) const {
    if (fd_ < 0) return Status::Internal("InputFile::ReadExact on a closed file");
    auto* p = static_cast<char*>(dst);
    size_t done = 0;
    while (done < n) {
        const ssize_t got = ::pread(fd_, p + done, n - done, static_cast<off_t>(offset + done));
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) return Status::BadInput("reading " + path_ + ": " + Errno());
        if (got == 0)
            return Status::BadInput(path_ + " is truncated: it ends at byte " +
                                    std::to_string(offset + done) + ", reading " +
                                    std::to_string(n) + " bytes at " + std::to_string(offset));
        done += static_cast<size_t>(got);
    }
    return Status::Ok();
}

Result<std::vector<char>> InputFile::ReadExact(uint64_t offset, size_t n) const {
    if (offset > size_ || n > size_ - offset)
        return Status::BadInput(path_ + " is truncated: " + std::to_string(size_) +
                                " bytes, reading " + std::to_string(n) + " bytes at " +
                                std::to_string(offset));
    std::vector<char> bytes;
    Status s = Allocate(bytes, n, path_);
    if (s.ok()) s = ReadExact(offset, bytes.data(), n);
    if (!s.ok()) return s;
    return bytes;
}

namespace {

// The whole file into a std::vector<char> or std::string: size capped, allocation checked.
template <typename Buffer>
Result<Buffer> ReadAll(const std::string& path, uint64_t max_bytes) {
    auto file = InputFile::Open(path);
    if (!file.ok()) return file.status();
    if (Status s = file->CheckSize(max_bytes); !s.ok()) return s;
    const size_t n = static_cast<size_t>(file->size());
    Buffer bytes;
    Status s = Allocate(bytes, n, path);
    if (s.ok()) s = file->ReadExact(0, bytes.data(), n);
    if (!s.ok()) return s;
    return bytes;
}

}  // namespace

Result<std::vector<char>> ReadWholeFile(const std::string& path, uint64_t max_bytes) {
    return ReadAll<std::vector<char>>(path, max_bytes);
}

Result<std::string> ReadFileToString(const std::string& path, uint64_t max_bytes) {
    return ReadAll<std::string>(path, max_bytes);
}

}  // namespace coral
