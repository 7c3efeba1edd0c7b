/// \file io/codec_plugin.hpp (internal)
/// Reads and writes images in the formats libwrinkle does not decode itself, through
/// the plugin of codec_plugin_abi.hpp, loaded once on first use.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace wrinkle::detail {

/// cv::imread(path, flags) through the plugin. Returns an empty Mat when OpenCV cannot
/// decode the file; throws IoError naming `path`, `format` and the plugin's file when
/// the plugin is missing or fails.
cv::Mat pluginRead(const std::string& path, int flags, const std::string& format);

/// cv::imwrite(path, image) through the plugin; `target` is the name reported in
/// errors (the final name when `path` is a temporary one). Throws IoError.
void pluginWrite(const std::string& path, const cv::Mat& image, const std::string& target, const std::string& format);

}  // namespace wrinkle::detail
