// The projective association step shared by the rigid ICP (registration/rigid_icp.cpp)
// and the tracker's weight / joint fit (track/tracker.cpp): a point in the camera
// frame is projected to its pixel, whose back-projected depth point and normal
// become its point-to-plane partner (Rusinkiewicz & Levoy 2001, "projection").
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>

#include "capture/detail_depth_normal.hpp"

namespace wrinkle::detail {

/// p (camera frame, metres) -> the depth point q under its pixel and that pixel's
/// normal m (toward the camera). False when p is behind the camera or outside the
/// image, the pixel is invalid, |p - q|^2 > maxDist2, or the normal is undefined
/// (neighbours farther than `jump` in depth). On success `pixel`, when given, is that
/// pixel (u, v): the caller's window lookups need not project p again.
inline bool projectiveMatch(const cv::Mat& depth, const FastIntrinsics& k, const Eigen::Vector3f& p, float maxDist2,
                            float jump, Eigen::Vector3f& q, Eigen::Vector3f& m, Eigen::Vector2i* pixel = nullptr) {
    if (!(p.z() > 0)) return false;
    const float iz = 1.f / p.z();
    const int u = static_cast<int>(std::floor(k.fx * p.x() * iz + k.cx + 0.5f));
    const int v = static_cast<int>(std::floor(k.fy * p.y() * iz + k.cy + 0.5f));
    if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return false;
    const float z = depth.ptr<float>(v)[u];
    if (!(z > 0)) return false;
    q = k.unproject(u, v, z);
    if ((p - q).squaredNorm() > maxDist2) return false;
    if (pixel) *pixel = Eigen::Vector2i(u, v);
    return fastNormal(depth, k, u, v, z, jump, m);
}

}  // namespace wrinkle::detail
