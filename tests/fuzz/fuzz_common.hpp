// Shared by the libFuzzer targets: readers take paths, so each input is written
// to a per-process temporary file with the right extension first. A reader may
// throw wrinkle::Error (that is the contract for bad input); anything else
// (a crash, a sanitizer report, another exception type, a hang) is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "wrinkle/error.hpp"

namespace wrinkle::fuzz {

inline std::string writeInput(const uint8_t* data, size_t size, const std::string& ext) {
    const std::string path = "/tmp/wrinkle_fuzz_" + std::to_string(::getpid()) + ext;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size) std::fwrite(data, 1, size, f);
    std::fclose(f);
    return path;
}

template <class F>
int runReader(const uint8_t* data, size_t size, const std::string& ext, F&& read) {
    const std::string path = writeInput(data, size, ext);
    try {
        read(path);
    } catch (const wrinkle::Error&) {
        // expected outcome for bad input
    }
    std::remove(path.c_str());
    return 0;
}

}  // namespace wrinkle::fuzz
