// Helpers shared by the test files.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle::test {

/// The real-data folder: $WRINKLE_DATA_DIR, else ../shared/data beside the
/// source tree. Empty when neither exists.
inline std::string dataDir() {
    if (const char* env = std::getenv("WRINKLE_DATA_DIR"); env && *env) {
        if (std::filesystem::is_directory(env)) return env;
        return {};
    }
    const std::filesystem::path p = std::filesystem::path(WRINKLE_SOURCE_DIR) / ".." / "shared" / "data";
    if (std::filesystem::is_directory(p)) return std::filesystem::weakly_canonical(p).string();
    return {};
}

/// A fresh empty temporary folder for one test, removed by the caller if wanted.
inline std::filesystem::path tempDir(const std::string& name) {
    auto p = std::filesystem::temp_directory_path() / ("wrinkle_test_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p;
}

/// Two triangles on the unit square in z = 0 (counter-clockwise seen from +z).
inline FaceMesh unitQuad() {
    FaceMesh m;
    m.vertices.resize(4, 3);
    m.vertices << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
    m.triangles.resize(2, 3);
    m.triangles << 0, 1, 2, 0, 2, 3;
    return m;
}

/// Path of a built tool (wrinkle-extract, wrinkle-synth, face-track, facelab).
inline std::string toolPath(const std::string& tool) {
    return std::string(WRINKLE_TOOLS_DIR) + "/" + tool;
}

}  // namespace wrinkle::test

/// Skips the test with a reason when ../shared/data (or $WRINKLE_DATA_DIR) is absent;
/// otherwise defines `const std::string data` (the folder).
#define WRINKLE_REQUIRE_DATA(subdir)                                                                   \
    const std::string data = ::wrinkle::test::dataDir();                                              \
    if (data.empty() || !std::filesystem::is_directory(data + "/" + (subdir)))                        \
        GTEST_SKIP() << "real data not found (set WRINKLE_DATA_DIR or place ../shared/data): " << (subdir)
