#include "wrinkle/io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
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
    // Writers name the file they were given; errors should name the result file.
    auto named = [&](const std::string& message) {
        std::string m = message;
        const std::string t = tmp.string();
        for (size_t at = m.find(t); at != std::string::npos; at = m.find(t, at + path.size())) m.replace(at, t.size(), path);
        return m;
    };
    try {
        write(tmp.string());
    } catch (const IoError& e) {
        fs::remove(tmp, ec);
        throw IoError(named(e.what()));
    } catch (const InvalidInputError& e) {
        fs::remove(tmp, ec);
        throw InvalidInputError(named(e.what()));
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

void checkWritableFolder(const std::string& dir) {
    std::error_code ec;
    // the topmost folder that does not exist yet: removed again afterwards
    fs::path created;
    for (fs::path p = fs::path(dir); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
        created = p;
        if (p == p.parent_path()) break;
    }
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) {
        const std::string why = ec ? ec.message() : std::string("not a folder");
        if (!created.empty()) fs::remove_all(created, ec);
        throw IoError(fileMessage(dir, "cannot create the output folder: " + why));
    }
    const fs::path probe = fs::path(dir) / (".write-probe-" + std::to_string(::getpid()));
    bool ok = false;
    if (std::FILE* f = std::fopen(probe.c_str(), "wb")) {
        ok = std::fputs("probe\n", f) >= 0;
        ok = (std::fclose(f) == 0) && ok;
    }
    const int err = errno;
    fs::remove(probe, ec);
    if (!created.empty()) fs::remove_all(created, ec);
    if (!ok) throw IoError(fileMessage(dir, std::string("output folder is not writable: ") + std::strerror(err)));
}

}  // namespace wrinkle
