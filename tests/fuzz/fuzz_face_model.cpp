// Fuzzes the compact face model reader (model/face_model_io.hpp). Most inputs fail the
// checksum, so half of them get a correct checksum patched into the header first: the
// structural checks (counts, sizes, indices, names) are what is fuzzed then.
#include <cstring>

#include "fuzz_common.hpp"
#include "wrinkle/model/face_model_io.hpp"

namespace {
uint64_t fnv1a(const char* p, size_t n) {
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(p[i]);
        h *= 1099511628211ull;
    }
    return h;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string bytes(reinterpret_cast<const char*>(data), size);
    if (size >= 73 && (data[size - 1] & 1)) {  // seal: checksum of the payload at offset 60
        const uint64_t h = fnv1a(bytes.data() + 72, bytes.size() - 72);
        std::memcpy(&bytes[60], &h, sizeof h);
    }
    try {
        wrinkle::parseFaceModel(bytes, "fuzz.wfm");
    } catch (const wrinkle::Error&) {
        // expected outcome for bad input
    }
    return 0;
}
