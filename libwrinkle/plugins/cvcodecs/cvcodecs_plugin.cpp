// The image codec plugin (io/codec_plugin_abi.hpp): OpenCV's imread/imwrite behind a
// C interface, for the formats libwrinkle does not decode itself. The only target that
// links opencv_imgcodecs; libwrinkle loads it with dlopen on first need.
#include <cstdio>
#include <exception>
#include <opencv2/imgcodecs.hpp>

#include "io/codec_plugin_abi.hpp"

namespace {
void say(char* err, size_t n, const char* msg) {
    if (err && n) std::snprintf(err, n, "%s", msg);
}
}  // namespace

extern "C" {

__attribute__((visibility("default"))) int wrinkle_cvcodecs_abi() { return WRINKLE_CVCODECS_ABI; }

__attribute__((visibility("default"))) int wrinkle_cvcodecs_read(const char* path, int flags, cv::Mat* out, char* err,
                                                                 size_t errSize) {
    try {
        *out = cv::imread(path, flags);
        return 0;  // empty when OpenCV cannot decode it: the caller says so
    } catch (const std::exception& e) {
        say(err, errSize, e.what());
    } catch (...) {
        say(err, errSize, "unknown error");
    }
    return 1;
}

__attribute__((visibility("default"))) int wrinkle_cvcodecs_write(const char* path, const cv::Mat* image, char* err,
                                                                  size_t errSize) {
    try {
        if (cv::imwrite(path, *image)) return 0;
        say(err, errSize, "OpenCV could not write it (no space left, unwritable folder or unknown extension)");
    } catch (const std::exception& e) {
        say(err, errSize, e.what());
    } catch (...) {
        say(err, errSize, "unknown error");
    }
    return 1;
}
}
