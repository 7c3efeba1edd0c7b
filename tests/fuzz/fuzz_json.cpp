// Fuzzes readJson and the camera JSON parser (the manifest entry points).
#include "fuzz_common.hpp"
#include "wrinkle/camera.hpp"
#include "wrinkle/io/json_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return wrinkle::fuzz::runReader(data, size, ".json", [](const std::string& p) {
        const nlohmann::json j = wrinkle::readJson(p);
        wrinkle::cameraFromJson(j, p);
    });
}
