// Fuzzes readDepthPng and readColorImage on PNG bytes.
#include "fuzz_common.hpp"
#include "wrinkle/io/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    wrinkle::fuzz::runReader(data, size, ".png", [](const std::string& p) { wrinkle::readDepthPng(p, 0.2); });
    return wrinkle::fuzz::runReader(data, size, ".png", [](const std::string& p) { wrinkle::readColorImage(p); });
}
