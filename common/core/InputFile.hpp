#pragma once
// Bounded reads of files that may be huge, sparse or hostile. The size is known (fstat) before
// anything is allocated, so a loader reads and checks its fixed-size header first and refuses a
// file over its cap before allocating for the rest; a buffer is never larger than the file, and
// allocation failure is a Status, not std::bad_alloc. Every error names the path.
// The cap is the defence against a file whose header is valid but whose size is absurd (a sparse
// file reads as zeros without using disk): keep it below the memory the process may use.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

class InputFile {
  public:
    // NOT_FOUND for a missing file; BAD_INPUT when it cannot be opened or is not a regular file.
    static Result<InputFile> Open(const std::string& path);

    ~InputFile();
    InputFile(InputFile&& other) noexcept;
    InputFile& operator=(InputFile&& other) noexcept;
    InputFile(const InputFile&) = delete;
    InputFile& operator=(const InputFile&) = delete;

    const std::string& path() const { return path_; }
    uint64_t size() const { return size_; }  // st_size at Open

    // BAD_INPUT "PATH is N bytes, exceeds the limit of M bytes" when size() > max_bytes.
    Status CheckSize(uint64_t max_bytes) const;
    // Exactly n bytes at offset into dst; BAD_INPUT ("truncated") when the file ends first.
    Status ReadExact(uint64_t offset, void* dst, size_t n) const;
    // The same into a new buffer; a range beyond size() is refused before anything is allocated.
    Result<std::vector<char>> ReadExact(uint64_t offset, size_t n) const;

  private:
    InputFile(std::string path, int fd, uint64_t size);
    void Close();

    std::string path_;
    int fd_ = -1;
    uint64_t size_ = 0;
};

// The whole file, refused before any allocation when it is larger than max_bytes.
Result<std::vector<char>> ReadWholeFile(const std::string& path, uint64_t max_bytes);
Result<std::string> ReadFileToString(const std::string& path, uint64_t max_bytes);

}  // namespace coral
