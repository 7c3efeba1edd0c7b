// Fuzzes the landmark model cache reader (detect/landmark_model_cache.hpp). Inputs whose
// last byte is odd get a consistent payload size and a correct checksum patched into the
// header first, so that the structural checks (counts, indices, tree shapes, values) are
// what is fuzzed; the others exercise the header checks. The bytes are copied to 8-byte
// aligned memory, as a mapped cache file is.
#include <cstring>
#include <vector>

#include "detect/landmark_model_cache.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::vector<uint64_t> aligned(size / 8 + 1);
    char* bytes = reinterpret_cast<char*>(aligned.data());
    if (size) std::memcpy(bytes, data, size);
    if (size >= 49 && (data[size - 1] & 1)) {
        uint32_t pathBytes = 0;
        std::memcpy(&pathBytes, bytes + 12, 4);
        const uint64_t padded = (uint64_t(pathBytes) + 7) / 8 * 8;
        if (padded <= size - 48) {
            const uint64_t payload = size - 48 - padded;
            std::memcpy(bytes + 32, &payload, 8);
        }
        const uint64_t h = wrinkle::detail::cacheChecksum(bytes + 48, size - 48);
        std::memcpy(bytes + 40, &h, 8);
    }
    try {
        wrinkle::detail::parsePredictorCache(bytes, size, {}, "fuzz.wlmc");
    } catch (const wrinkle::Error&) {
        // expected outcome for bad input
    }
    return 0;
}
