// Private: rasterizing furrows (polylines in a metric 2D frame) into height images.
#pragma once

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <vector>

#include "render/detail_random.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"

namespace wrinkle::detail {

/// Affine map from image pixels (x right, y down) to a metric frame in mm.
struct PixelToMm {
    Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    Eigen::Vector2d toMm(double x, double y) const { return A * Eigen::Vector2d(x, y) + b; }
    Eigen::Vector2d toPixel(const Eigen::Vector2d& mm) const { return A.inverse() * (mm - b); }
};

/// Draws one furrow (centre line `mm`, metric frame of `map`) into `layer` (min-combined)
/// and `mask`; fills `record` (polyline in pixels, length, box). Returns false when it
/// falls outside the image.
bool rasterFurrow(cv::Mat& layer, cv::Mat& mask, const PixelToMm& map, const std::vector<Eigen::Vector2d>& mm,
                  double depthMm, double widthMm, double sharpness, Wrinkle& record);

/// Band-limited pore noise with standard deviation `amplitudeMm` (CV_32F).
cv::Mat poreNoise(cv::Size size, double amplitudeMm, Rng& rng);

/// A smooth curve through start, control, end (quadratic Bezier), sampled every ~0.5 mm.
std::vector<Eigen::Vector2d> bezier(const Eigen::Vector2d& a, const Eigen::Vector2d& c, const Eigen::Vector2d& b);

}  // namespace wrinkle::detail
