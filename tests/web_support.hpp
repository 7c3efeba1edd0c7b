// Helpers of the tests that run node (glTF validator) and headless Chromium (viewer).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace wrinkle::test {

/// First of `names` found on PATH (absolute path), or "".
inline std::string findProgram(std::initializer_list<const char*> names) {
    const char* path = std::getenv("PATH");
    if (!path) return "";
    for (const char* n : names) {
        std::string p(path);
        size_t a = 0;
        while (a <= p.size()) {
            const size_t b = std::min(p.find(':', a), p.size());
            const std::filesystem::path c = std::filesystem::path(p.substr(a, b - a)) / n;
            std::error_code ec;
            if (!c.empty() && std::filesystem::is_regular_file(c, ec)) return c.string();
            a = b + 1;
        }
    }
    return "";
}

/// Runs a shell command; returns its exit status and its stdout (+ stderr when `merge`).
inline int runShell(const std::string& cmd, std::string* out = nullptr, bool merge = true) {
    FILE* p = ::popen((cmd + (merge ? " 2>&1" : " 2>/dev/null")).c_str(), "r");
    if (!p) return -1;
    std::string s;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) s.append(buf, n);
    const int st = ::pclose(p);
    if (out) *out = s;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// The npm folder the build installed (cmake/WrinkleWebPackages.cmake).
inline std::string npmModules() { return std::string(WRINKLE_BUILD_DIR) + "/npm/node_modules"; }

/// The browser profile of this test process: one folder under the temporary directory,
/// removed when the process ends.
inline std::string chromiumProfileDir() {
    struct Profile {
        std::filesystem::path dir =
            std::filesystem::temp_directory_path() / ("wrinkle_chromium_" + std::to_string(::getpid()));
        ~Profile() {
            std::error_code ec;
            std::filesystem::remove_all(dir, ec);
        }
    };
    static const Profile profile;
    return profile.dir.string();
}

/// Headless Chromium (Debian: chromium) with software WebGL (SwiftShader).
inline std::string chromiumCommand(const std::string& chromium, int w, int h) {
    return "'" + chromium + "' --headless=new --no-sandbox --disable-dev-shm-usage --hide-scrollbars --mute-audio " +
           "--use-angle=swiftshader --enable-unsafe-swiftshader --ignore-gpu-blocklist --no-first-run " +
           "--user-data-dir='" + chromiumProfileDir() + "' --window-size=" + std::to_string(w) +
           "," + std::to_string(h);
}

}  // namespace wrinkle::test
