#include "common/map/AtomicFile.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/map/Checksum.hpp"

namespace coral {
namespace {

constexpr size_t kBufferBytes = 1 << 20;

std::string Errno() { return std::strerror(errno); }

std::string DirName(const std::string& path) {
    const auto slash = path.find_last_of('/');
    if (slash == std::string::npos) return ".";
    return slash == 0 ? "/" : path.substr(0, slash);
}

}  // namespace

AtomicFileWriter::~AtomicFileWriter() { Abandon(); }

void AtomicFileWriter::Abandon() {
    if (fd_ >= 0) {
        ::close(fd_);
        fd_ = -1;
        ::unlink(temp_path_.c_str());
    }
}

Status AtomicFileWriter::Open(const std::string& path) {
    Abandon();
    path_ = path;
    temp_path_ = path + ".tmp." + std::to_string(::getpid());
    fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) return Status::BadInput("cannot create " + temp_path_ + ": " + Errno());
    buffer_.clear();
    buffer_.reserve(kBufferBytes);
    crc_ = 0;
    bytes_ = 0;
    return Status::Ok();
}

Status AtomicFileWriter::Write(const void* data, size_t size) {
    if (fd_ < 0) return Status::Internal("AtomicFileWriter::Write before Open");
    crc_ = Crc32c(data, size, crc_);
    bytes_ += size;
    const char* p = static_cast<const char*>(data);
    while (size > 0) {
        const size_t n = std::min(size, kBufferBytes - buffer_.size());
        buffer_.insert(buffer_.end(), p, p + n);
        p += n;
        size -= n;
        if (buffer_.size() == kBufferBytes) {
            Status s = Flush();
            if (!s.ok()) return s;
        }
    }
    return Status::Ok();
}

Status AtomicFileWriter::Flush() {
    size_t done = 0;
    while (done < buffer_.size()) {
        const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return Status::Internal("writing " + temp_path_ + ": " + Errno());
        done += static_cast<size_t>(n);
    }
    buffer_.clear();
    return Status::Ok();
}

Status AtomicFileWriter::Commit() {
    if (fd_ < 0) return Status::Internal("AtomicFileWriter::Commit before Open");
    Status s = Flush();
    if (!s.ok()) return s;
    if (::fsync(fd_) != 0) return Status::Internal("fsync " + temp_path_ + ": " + Errno());
    if (::close(fd_) != 0) {
        fd_ = -1;
        ::unlink(temp_path_.c_str());
        return Status::Internal("close " + temp_path_ + ": " + Errno());
    }
    fd_ = -1;
    if (::rename(temp_path_.c_str(), path_.c_str()) != 0) {
        const std::string why = Errno();
        ::unlink(temp_path_.c_str());
        return Status::Internal("rename " + temp_path_ + " -> " + path_ + ": " + why);
    }
    // The rename is durable only once the folder entry is on disk.
    const std::string dir = DirName(path_);
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd < 0) return Status::Internal("open folder " + dir + ": " + Errno());
    const int rc = ::fsync(dfd);
    ::close(dfd);
    if (rc != 0) return Status::Internal("fsync folder " + dir + ": " + Errno());
    return Status::Ok();
}

Result<std::vector<char>> ReadWholeFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT) return Status::NotFound(path + ": no such file");
        return Status::BadInput("cannot open " + path + ": " + Errno());
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        return Status::BadInput(path + " is not a regular file");
    }
    std::vector<char> bytes(static_cast<size_t>(st.st_size));
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            const std::string why = Errno();
            ::close(fd);
            return Status::BadInput("reading " + path + ": " + why);
        }
        if (n == 0) break;
        done += static_cast<size_t>(n);
    }
    ::close(fd);
    bytes.resize(done);
    return bytes;
}

}  // namespace coral
