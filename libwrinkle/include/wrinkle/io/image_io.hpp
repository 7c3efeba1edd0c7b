/// \file io/image_io.hpp
/// Images: 8-bit PNG/JPG through OpenCV, 16-bit depth PNG (millimetres), and
/// 32-bit float images with named channels as OpenEXR (heights `h` in mm,
/// gradients `gx`, `gy`, masks `mask`).
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace wrinkle {

/// Largest image side a reader accepts; larger images are refused (InvalidInputError).
constexpr int kMaxImageSide = 16384;

/// Reads an 8-bit colour image (CV_8UC3, BGR). 16-bit and 4-channel files are
/// converted (16-bit scaled to 8-bit, alpha dropped); grey files become 3 channels.
/// Throws IoError naming the file when it is missing or not a decodable image.
cv::Mat readColorImage(const std::string& path);

/// Reads an 8-bit single-channel image (masks: nonzero = on); colour files are
/// converted to grey, 16-bit scaled. Same checks and errors as readColorImage.
cv::Mat readGrayImage(const std::string& path);

/// Reads an image as stored (any depth and channel count, e.g. a 16-bit
/// displacement map), with the size limit and errors of readColorImage.
cv::Mat readImageUnchanged(const std::string& path);

/// Writes an 8-bit image (PNG or JPG by extension) atomically.
void writeImage(const std::string& path, const cv::Mat& image);

/// Reads a 16-bit depth PNG; returns CV_32F depth in metres (0 = invalid).
/// `millimetresPerUnit` is the file's scale (1 for mm PNGs; TUM uses 0.2, i.e. 5000 per m).
cv::Mat readDepthPng(const std::string& path, double millimetresPerUnit = 1.0);
/// Writes CV_32F metres as 16-bit PNG in units of `millimetresPerUnit` mm (0 = invalid).
void writeDepthPng(const std::string& path, const cv::Mat& depthMetres, double millimetresPerUnit = 1.0);

/// A float image with named channels (all CV_32FC1, same size).
struct ExrImage {
    std::vector<std::string> names;
    std::vector<cv::Mat> channels;
    /// String attributes of the header (read: every string attribute of the file; written
    /// as OpenEXR string attributes), e.g. synth/gradient_kind.hpp's kGradientKindAttribute.
    std::map<std::string, std::string> attributes;

    bool has(const std::string& name) const;
    /// The channel called `name`; throws InvalidInputError when absent.
    const cv::Mat& channel(const std::string& name) const;
    void add(const std::string& name, const cv::Mat& plane);
    int width() const { return channels.empty() ? 0 : channels.front().cols; }
    int height() const { return channels.empty() ? 0 : channels.front().rows; }
};

/// Reads every channel of an EXR file as float. Throws IoError naming the file.
ExrImage readExr(const std::string& path);
/// Reads and checks that `required` channels exist (InvalidInputError naming the file and channel).
ExrImage readExr(const std::string& path, const std::vector<std::string>& required);
/// Writes 32-bit float channels (lossless ZIP compression), atomically.
void writeExr(const std::string& path, const ExrImage& image);

}  // namespace wrinkle
