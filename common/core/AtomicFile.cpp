#include "common/core/AtomicFile.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>

#include "common/core/Checksum.hpp"

namespace coral {
namespace {

constexpr size_t kBufferBytes = 1 << 20;

std::string Errno() { return std::strerror(errno); }

std::string DirName(const std::string& path) {
    const auto slash = path.find_last_of('/');
    if (slash == std::string::npos) return ".";
    return slash == 0 ? "/" : path.substr(0, slash);
}

std::string BaseName(const std::string& path) {
    const auto slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

// The pid of "<base>.tmp.<pid>", or -1 when name is not a temp file of base.
pid_t TempFilePid(const std::string& name, const std::string& prefix) {
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 10 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
        return -1;
    const long long pid = std::stoll(digits);
    return pid > 0 && pid <= INT_MAX ? static_cast<pid_t>(pid) : -1;
}

// Best effort: a failure here must not stop the write, the stale file only wastes space.
void RemoveStaleTempFiles(const std::string& path) {
    const std::string dir = DirName(path);
    const std::string prefix = BaseName(path) + ".tmp.";
    DIR* d = ::opendir(dir.c_str());
    if (!d) return;
    const pid_t self = ::getpid();
    while (const dirent* e = ::readdir(d)) {
        const pid_t pid = TempFilePid(e->d_name, prefix);
        if (pid < 0 || pid == self) continue;
        // ESRCH: no such process. EPERM means it exists (another user's): leave its file alone.
        if (::kill(pid, 0) != 0 && errno == ESRCH) ::unlinkat(::dirfd(d), e->d_name, 0);
    }
    ::closedir(d);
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
    RemoveStaleTempFiles(path);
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

Status WriteFileAtomically(const std::string& path, const void* data, size_t size) {
    AtomicFileWriter out;
    Status s = out.Open(path);
    if (s.ok()) s = out.Write(data, size);
    if (s.ok()) s = out.Commit();
    return s;
}

}  // namespace coral
