#pragma once
// Remote LOAD/SAVE paths must resolve (symlinks and ".." followed) inside an allowed folder,
// so a client cannot make the server read or overwrite arbitrary files.
#include <string>
#include <vector>

#include "common/core/Status.hpp"

namespace coral::server {

class MapPathPolicy {
  public:
    explicit MapPathPolicy(const std::vector<std::string>& allowed_dirs);

    // The resolved path, or DENIED (outside every allowed folder), NOT_FOUND (for_reading and
    // no such file; for writing: no such folder) or BAD_INPUT (empty or not a regular file).
    Result<std::string> Resolve(const std::string& path, bool for_reading) const;
    const std::vector<std::string>& allowed() const { return allowed_; }

  private:
    std::vector<std::string> allowed_;  // canonical folders
};

}  // namespace coral::server
