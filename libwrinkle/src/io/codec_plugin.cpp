#include "io/codec_plugin.hpp"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <vector>

#include "io/codec_plugin_abi.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle::detail {
namespace {

struct Plugin {
    wrinkle_cvcodecs_read_fn read = nullptr;
    wrinkle_cvcodecs_write_fn write = nullptr;
    std::string problem;  ///< non-empty: not loaded, and why (names the files tried)
};

// Where the plugin may be: next to the object that holds this code (libwrinkle.so in
// the build or install tree; the executable when libwrinkle is static), then the
// build and install folders CMake names.
std::vector<std::string> candidates() {
    std::vector<std::string> dirs;
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&candidates), &info) && info.dli_fname && *info.dli_fname) {
        std::error_code ec;
        const auto p = std::filesystem::weakly_canonical(info.dli_fname, ec);
        dirs.push_back((ec ? std::filesystem::path(info.dli_fname) : p).parent_path().string());
    }
#ifdef WRINKLE_PLUGIN_BUILD_DIR
    dirs.push_back(WRINKLE_PLUGIN_BUILD_DIR);
#endif
#ifdef WRINKLE_PLUGIN_INSTALL_DIR
    dirs.push_back(WRINKLE_PLUGIN_INSTALL_DIR);
#endif
    std::vector<std::string> files;
    for (const auto& d : dirs) {
        const std::string f = (std::filesystem::path(d) / WRINKLE_CVCODECS_PLUGIN_FILE).string();
        if (std::find(files.begin(), files.end(), f) == files.end()) files.push_back(f);
    }
    return files;
}

Plugin load() {
    Plugin p;
    const std::vector<std::string> files = candidates();
    for (const auto& f : files) {
        std::error_code ec;
        if (!std::filesystem::exists(f, ec)) continue;
        void* h = dlopen(f.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!h) {
            const char* e = dlerror();
            p.problem = "the image codec plugin " + f + ", which cannot be loaded: " + (e ? e : "dlopen failed");
            return p;
        }
        auto abi = reinterpret_cast<wrinkle_cvcodecs_abi_fn>(dlsym(h, "wrinkle_cvcodecs_abi"));
        p.read = reinterpret_cast<wrinkle_cvcodecs_read_fn>(dlsym(h, "wrinkle_cvcodecs_read"));
        p.write = reinterpret_cast<wrinkle_cvcodecs_write_fn>(dlsym(h, "wrinkle_cvcodecs_write"));
        if (!abi || !p.read || !p.write || abi() != WRINKLE_CVCODECS_ABI) {
            p.read = nullptr;
            p.write = nullptr;
            p.problem = "the image codec plugin " + f + ", which is another version than this libwrinkle's";
        }
        return p;  // the handle stays open for the life of the process
    }
    p.problem = "the image codec plugin " WRINKLE_CVCODECS_PLUGIN_FILE ", which is missing (looked for";
    for (const auto& f : files) p.problem += " " + f;
    p.problem += ")";
    return p;
}

const Plugin& plugin() {
    static std::once_flag once;
    static Plugin p;
    std::call_once(once, [] { p = load(); });
    return p;
}

}  // namespace

cv::Mat pluginRead(const std::string& path, int flags, const std::string& format) {
    const Plugin& p = plugin();
    if (!p.read) throw IoError(fileMessage(path, "reading " + format + " images needs " + p.problem));
    cv::Mat out;
    char err[512] = "";
    if (p.read(path.c_str(), flags, &out, err, sizeof err) != 0)
        throw IoError(fileMessage(path, std::string("cannot decode ") + format + " image: " + err));
    return out;
}

void pluginWrite(const std::string& path, const cv::Mat& image, const std::string& target, const std::string& format) {
    const Plugin& p = plugin();
    if (!p.write) throw IoError(fileMessage(target, "writing " + format + " images needs " + p.problem));
    char err[512] = "";
    if (p.write(path.c_str(), &image, err, sizeof err) != 0)
        throw IoError(fileMessage(target, std::string("cannot write ") + format + " image: " + err));
}

}  // namespace wrinkle::detail
