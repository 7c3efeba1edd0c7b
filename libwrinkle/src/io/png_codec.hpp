/// \file io/png_codec.hpp (internal)
/// PNG through libpng, pixels as cv::imread(IMREAD_UNCHANGED) gives them: 8- or
/// 16-bit, 1 channel (grey), 3 (BGR) or 4 (BGRA; grey+alpha and palettes with
/// transparency become BGRA). Linked directly so that reading and writing PNGs
/// does not load OpenCV's imgcodecs and its ~140 libraries at start-up.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace wrinkle::detail {

/// Whether `head` (the first bytes of a file, at least 8) is a PNG signature.
bool isPngSignature(const unsigned char* head, size_t n);

/// Decodes a PNG file as stored. Throws IoError naming `path` when libpng refuses it.
cv::Mat readPng(const std::string& path);

/// Encodes an 8- or 16-bit image with 1, 3 (BGR) or 4 (BGRA) channels; other depths
/// are converted to 8-bit as cv::imwrite does. `level` is zlib's (0..9); OpenCV's
/// imwrite default is 1 with the RLE strategy (`rle`). Throws IoError naming `what`.
std::vector<unsigned char> encodePng(const cv::Mat& image, int level, bool rle, const std::string& what);

}  // namespace wrinkle::detail
