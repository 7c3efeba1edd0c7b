/// \file detect/regions_io.hpp
/// Files of the detection stage: regions JSON (pixel boxes with line statistics,
/// epsilon and options used, landmarks, provenance), user boxes from JSON, and a
/// debug overlay image that a person can check at a glance.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/detect/wrinkle_regions.hpp"

namespace wrinkle {

/// {"image": {"width","height"}, "regions": [{"x","y","width","height","source",
/// "lines","pixels","mean_strength","orientation_deg","longest_line"}], "epsilon",
/// "gradient_spread", "edge_points", "lines_kept", "lines_removed" {by reason},
/// "min_line_length", "cluster_distance", "region_margin", "local_epsilon_window",
/// "chain_gap", "min_line_contrast", "cluster_max_angle_deg", "reason", "landmarks"}.
nlohmann::json toJson(const DetectResult& result);

/// Writes toJson(result) plus a provenance block (tool name) atomically.
void writeRegionsJson(const std::string& path, const DetectResult& result, const std::string& tool = "libwrinkle");

/// Reads user rectangles from JSON: {"regions": [{"x","y","width","height"}...]}
/// (so a regions file can be fed back), {"boxes": [[x,y,w,h]...]} or a bare array
/// of either form. Throws IoError / InvalidInputError naming the file.
std::vector<cv::Rect> readUserBoxes(const std::string& path);

/// Parses "x,y,w,h" (w, h > 0); throws InvalidInputError naming `what`.
cv::Rect parseBox(const std::string& text, const std::string& what = "--box");

/// Debug overlay (CV_8UC3) on the dimmed grey image: edge points dark blue,
/// kept lines green, removed lines red (features), orange (short, faint) or grey
/// (outside face / excluded), feature outlines magenta, landmarks cyan, auto
/// regions yellow boxes, user boxes blue boxes, and a legend line.
cv::Mat drawDetectOverlay(const cv::Mat& image, const DetectResult& result);

}  // namespace wrinkle
