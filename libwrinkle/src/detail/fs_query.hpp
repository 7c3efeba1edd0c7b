// Non-throwing file-system queries for paths that come from input files.
// std::filesystem::exists(path) and friends throw filesystem_error when the
// query itself fails (a name longer than NAME_MAX, a permission error on a
// parent folder, ...): fuzzing the TUM reader found a 300-byte file name in
// depth.txt that escaped as std::terminate. These return false instead, so the
// caller reports "missing" / "not found" with the file name.
#pragma once

#include <filesystem>
#include <system_error>

namespace wrinkle::detail {

inline bool pathExists(const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::exists(p, ec) && !ec;
}

inline bool isDirectory(const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::is_directory(p, ec) && !ec;
}

inline bool isRegularFile(const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::is_regular_file(p, ec) && !ec;
}

}  // namespace wrinkle::detail
