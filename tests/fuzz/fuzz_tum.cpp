// Fuzzes the TUM RGB-D association files: the input is split at the first 0xFF
// byte into depth.txt and rgb.txt of a folder whose image files are missing, so
// parsing, association and the missing-frame path all run.
#include <filesystem>
#include <fstream>

#include "fuzz_common.hpp"
#include "wrinkle/capture/frame_sources.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("wrinkle_fuzz_tum_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    size_t split = 0;
    while (split < size && data[split] != 0xFF) ++split;
    std::ofstream(dir / "depth.txt", std::ios::binary).write(reinterpret_cast<const char*>(data), split);
    const size_t rest = split < size ? size - split - 1 : 0;
    std::ofstream(dir / "rgb.txt", std::ios::binary).write(reinterpret_cast<const char*>(data) + size - rest, rest);
    try {
        auto src = wrinkle::openTumFolder(dir.string());
        wrinkle::Frame f;
        for (int i = 0; i < 64 && src->next(f); ++i) {
        }
    } catch (const wrinkle::Error&) {
    }
    return 0;
}
