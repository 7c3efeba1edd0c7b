// Fuzzes readExr (OpenEXR with named float channels).
#include "fuzz_common.hpp"
#include "wrinkle/io/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return wrinkle::fuzz::runReader(data, size, ".exr", [](const std::string& p) { wrinkle::readExr(p); });
}
