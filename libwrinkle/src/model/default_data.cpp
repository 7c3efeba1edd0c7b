// Locating the repository's default data (data/ in the source tree, share/wrinkle when installed).
#include "wrinkle/model/default_data.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "wrinkle/error.hpp"
#include "wrinkle/model/face_model_io.hpp"

#ifndef WRINKLE_SOURCE_DATA_DIR
#define WRINKLE_SOURCE_DATA_DIR ""
#endif
#ifndef WRINKLE_INSTALL_DATA_DIR
#define WRINKLE_INSTALL_DATA_DIR ""
#endif

namespace wrinkle {

namespace fs = std::filesystem;

namespace {
std::string programShareDir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec || exe.empty()) return "";
    return (exe.parent_path().parent_path() / "share" / "wrinkle").string();
}
}  // namespace

std::vector<std::string> defaultDataSearchPath() {
    if (const char* env = std::getenv("WRINKLE_DEFAULTS_DIR"); env && *env) return {env};
    std::vector<std::string> dirs;
    for (const std::string& d : {std::string(WRINKLE_SOURCE_DATA_DIR), std::string(WRINKLE_INSTALL_DATA_DIR), programShareDir()})
        if (!d.empty()) dirs.push_back(d);
    return dirs;
}

std::string findDefaultData(const std::string& entry) {
    const auto dirs = defaultDataSearchPath();
    std::string tried;
    for (const auto& d : dirs) {
        std::error_code ec;
        const fs::path p = fs::path(d) / entry;
        if (fs::exists(p, ec)) return p.string();
        tried += (tried.empty() ? "" : ", ") + d;
    }
    const bool env = std::getenv("WRINKLE_DEFAULTS_DIR") && *std::getenv("WRINKLE_DEFAULTS_DIR");
    throw IoError(fileMessage(entry, std::string("default data not found in ") + (env ? "$WRINKLE_DEFAULTS_DIR " : "") +
                                         (tried.empty() ? "(no folder configured)" : tried) +
                                         " (scripts/make-default-data.sh makes it; WRINKLE_DEFAULTS_DIR overrides)"));
}

FaceModel loadDefaultFaceModel() { return readFaceModel(findDefaultData(kDefaultFaceModelFile)); }

}  // namespace wrinkle
