#include "server/MapPathPolicy.hpp"

#include <filesystem>

namespace coral::server {

namespace fs = std::filesystem;

namespace {

bool IsInside(const fs::path& path, const fs::path& dir) {
    auto p = path.begin();
    for (auto d = dir.begin(); d != dir.end(); ++d, ++p) {
        if (d->empty()) continue;  // trailing separator
        if (p == path.end() || *p != *d) return false;
    }
    return true;
}

}  // namespace

MapPathPolicy::MapPathPolicy(const std::vector<std::string>& allowed_dirs) {
    for (const auto& dir : allowed_dirs) {
        std::error_code ec;
        fs::path canonical = fs::weakly_canonical(fs::absolute(dir), ec);
        if (!ec) allowed_.push_back(canonical.string());
    }
}

Result<std::string> MapPathPolicy::Resolve(const std::string& path, bool for_reading) const {
    if (path.empty()) return Status::BadInput("map path is empty");
    if (path.size() > 4096) return Status::BadInput("map path is longer than 4096 characters");
    if (allowed_.empty())
        return Status::Denied("the server allows no map folders (allowed_map_dirs is empty)");
    std::error_code ec;
    const fs::path resolved = fs::weakly_canonical(fs::absolute(path), ec);
    if (ec) return Status::BadInput("cannot resolve map path " + path + ": " + ec.message());
    bool inside = false;
    for (const auto& dir : allowed_) inside = inside || IsInside(resolved, dir);
    if (!inside) {
        std::string list;
        for (const auto& dir : allowed_) list += (list.empty() ? "" : ", ") + dir;
        return Status::Denied("map path " + resolved.string() +
                              " is outside the allowed folders (" + list + ")");
    }
    if (for_reading) {
        if (!fs::exists(resolved, ec))
            return Status::NotFound("map file " + resolved.string() + " does not exist");
        if (!fs::is_regular_file(resolved, ec))
            return Status::BadInput(resolved.string() + " is not a regular file");
    } else {
        if (!fs::is_directory(resolved.parent_path(), ec)) {
            return Status::NotFound("folder " + resolved.parent_path().string() +
                                    " does not exist");
        }
        if (fs::is_directory(resolved, ec))
            return Status::BadInput(resolved.string() + " is a folder");
    }
    return resolved.string();
}

}  // namespace coral::server
