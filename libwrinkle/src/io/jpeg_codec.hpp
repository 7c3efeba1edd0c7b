/// \file io/jpeg_codec.hpp (internal)
/// JPEG through libjpeg(-turbo), pixels as cv::imread(IMREAD_UNCHANGED) gives them:
/// 8-bit grey (1 channel) or colour (3 channels, BGR). Linked directly for the same
/// start-up reason as png_codec.hpp.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace wrinkle::detail {

/// Whether `head` (the first bytes of a file) starts a JPEG stream (SOI marker).
bool isJpegSignature(const unsigned char* head, size_t n);

/// Decodes a grey or YCbCr/RGB JPEG file. Returns an empty Mat for colour spaces this
/// codec leaves to the plugin (CMYK/YCCK); throws IoError naming `path` when the file
/// cannot be decoded.
cv::Mat readJpeg(const std::string& path);

/// Encodes an 8-bit image with 1, 3 (BGR) or 4 (BGRA, alpha dropped) channels at
/// `quality` (OpenCV's imwrite default is 95). Throws IoError naming `what`.
std::vector<unsigned char> encodeJpeg(const cv::Mat& image, int quality, const std::string& what);

}  // namespace wrinkle::detail
