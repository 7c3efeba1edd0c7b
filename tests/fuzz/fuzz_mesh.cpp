// Fuzzes readMesh on OBJ, PLY and OFF: the first input byte picks the format.
#include "fuzz_common.hpp"
#include "wrinkle/io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    static const char* exts[] = {".obj", ".ply", ".off"};
    const char* ext = exts[data[0] % 3];
    return wrinkle::fuzz::runReader(data + 1, size - 1, ext, [](const std::string& p) { wrinkle::readMesh(p); });
}
