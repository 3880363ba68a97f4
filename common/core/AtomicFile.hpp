#pragma once
// Crash-safe file replacement: write to a temp file in the same folder, fsync it, rename it over
// the target, fsync the folder. Until Commit() the old file is untouched; a writer destroyed
// without Commit() (error, exception) removes its temp file. A killed process leaves at most a
// stale "<path>.tmp.<pid>" beside an intact old file; the next Open() for the same path removes
// the stale temp files whose process no longer exists, so repeated crashes do not fill the disk.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

class AtomicFileWriter {
  public:
    AtomicFileWriter() = default;
    ~AtomicFileWriter();
    AtomicFileWriter(const AtomicFileWriter&) = delete;
    AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

    // Creates "<path>.tmp.<pid>", first removing "<path>.tmp.<other pid>" files left by processes
    // that are gone (kill(pid, 0) fails with ESRCH; a live or foreign-owned pid's file stays).
    Status Open(const std::string& path);
    // Buffered; every byte also goes into the running CRC-32C (see crc()).
    Status Write(const void* data, size_t size);
    uint32_t crc() const { return crc_; }
    uint64_t bytes_written() const { return bytes_; }
    const std::string& temp_path() const { return temp_path_; }
    // Flushes, fsyncs, renames over the target and fsyncs the folder.
    Status Commit();

  private:
    Status Flush();
    void Abandon();

    int fd_ = -1;
    std::string path_;
    std::string temp_path_;
    std::vector<char> buffer_;
    uint32_t crc_ = 0;
    uint64_t bytes_ = 0;
};

// Writes size bytes to path with an AtomicFileWriter (temp file, fsync, rename, folder fsync).
Status WriteFileAtomically(const std::string& path, const void* data, size_t size);

// Reading: common/core/InputFile.hpp (bounded, header-first).

}  // namespace coral
