// Fast inline point/normal lookups in a depth image (float intrinsics), shared by
// the projective ICP and the tracker's correspondence search.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>

#include "wrinkle/camera.hpp"

namespace wrinkle::detail {

struct FastIntrinsics {
    float fx, fy, cx, cy, ifx, ify;
    explicit FastIntrinsics(const Intrinsics& k)
        : fx(static_cast<float>(k.fx)), fy(static_cast<float>(k.fy)), cx(static_cast<float>(k.cx)),
          cy(static_cast<float>(k.cy)), ifx(1.f / fx), ify(1.f / fy) {}
    Eigen::Vector3f unproject(int u, int v, float z) const { return {(u - cx) * ifx * z, (v - cy) * ify * z, z}; }
};

/// Normal at (u, v) (z > 0 already read) by central differences, one-sided at
/// holes/silhouettes; oriented toward the camera. False when undefined.
inline bool fastNormal(const cv::Mat& depth, const FastIntrinsics& k, int u, int v, float z, float jump,
                       Eigen::Vector3f& n) {
    const int w = depth.cols, h = depth.rows;
    const float* row = depth.ptr<float>(v);
    auto ok = [&](float zz) { return zz > 0 && std::abs(zz - z) < jump; };
    const float zl = u > 0 ? row[u - 1] : 0.f, zr = u + 1 < w ? row[u + 1] : 0.f;
    const float zu = v > 0 ? depth.ptr<float>(v - 1)[u] : 0.f, zd = v + 1 < h ? depth.ptr<float>(v + 1)[u] : 0.f;
    const bool l = ok(zl), r = ok(zr), up = ok(zu), dn = ok(zd);
    if (!(l || r) || !(up || dn)) return false;
    const Eigen::Vector3f c = k.unproject(u, v, z);
    const Eigen::Vector3f dx = (r ? k.unproject(u + 1, v, zr) : c) - (l ? k.unproject(u - 1, v, zl) : c);
    const Eigen::Vector3f dy = (dn ? k.unproject(u, v + 1, zd) : c) - (up ? k.unproject(u, v - 1, zu) : c);
    n = dy.cross(dx);
    const float len2 = n.squaredNorm();
    if (!(len2 > 0)) return false;
    n *= 1.f / std::sqrt(len2);
    if (n.dot(c) > 0) n = -n;
    return true;
}

}  // namespace wrinkle::detail
