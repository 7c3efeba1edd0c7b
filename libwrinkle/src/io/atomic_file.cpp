#include "wrinkle/io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <system_error>

#include "wrinkle/error.hpp"

namespace fs = std::filesystem;

namespace wrinkle {

void writeAtomically(const std::string& path, const std::function<void(const std::string& tmpPath)>& write) {
    static std::atomic<unsigned> counter{0};
    const fs::path target(path);
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw IoError(fileMessage(path, "folder '" + dir.string() + "' does not exist"));
    // Same folder (same file system, so rename is atomic), same extension.
    const fs::path tmp = dir / ("." + target.stem().string() + ".tmp" + std::to_string(::getpid()) + "_" +
                                std::to_string(counter++) + target.extension().string());
    try {
        write(tmp.string());
    } catch (...) {
        fs::remove(tmp, ec);
        throw;
    }
    if (!fs::exists(tmp, ec)) throw IoError(fileMessage(path, "writer produced no file"));
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw IoError(fileMessage(path, "cannot move the finished file into place: " + ec.message()));
    }
}

void ensureDirectory(const std::string& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) throw IoError(fileMessage(dir, "cannot create folder: " + ec.message()));
}

}  // namespace wrinkle
