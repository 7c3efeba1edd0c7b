/// \file io/codec_plugin_abi.hpp (internal)
/// The C interface of the image codec plugin (plugins/cvcodecs, libwrinkle_cvcodecs.so):
/// the only library that links OpenCV's imgcodecs. libwrinkle dlopen()s it on the first
/// image in a format other than PNG or JPEG (BMP, TIFF, WebP, PNM, ...), so that no
/// process pays imgcodecs' start-up cost (its dependencies: GDAL, DICOM, proj, ...)
/// unless it needs one of those formats. Plugin and library share libopencv_core, so a
/// cv::Mat crosses the boundary by pointer.
#pragma once

#include <cstddef>

namespace cv {
class Mat;
}

/// File name of the plugin, next to libwrinkle.so in the build and the install tree.
#define WRINKLE_CVCODECS_PLUGIN_FILE "libwrinkle_cvcodecs.so"
/// Version of this interface; the loader refuses a plugin that reports another.
#define WRINKLE_CVCODECS_ABI 1

extern "C" {
/// Returns WRINKLE_CVCODECS_ABI.
typedef int (*wrinkle_cvcodecs_abi_fn)();
/// cv::imread(path, flags) into *out. Returns 0 on success; else writes a message to err.
typedef int (*wrinkle_cvcodecs_read_fn)(const char* path, int flags, cv::Mat* out, char* err, size_t errSize);
/// cv::imwrite(path, *image). Returns 0 on success; else writes a message to err.
typedef int (*wrinkle_cvcodecs_write_fn)(const char* path, const cv::Mat* image, char* err, size_t errSize);
}
