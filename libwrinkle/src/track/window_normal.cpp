// A depth normal and a mean depth point over a (2r+1)^2 window for the tracker's point-to-plane rows
// (tracker_impl.hpp).
#include <cmath>

#include "capture/detail_depth_normal.hpp"
#include "tracker_impl.hpp"

namespace wrinkle::track_detail {

bool windowNormal(const cv::Mat& depth, const Intrinsics& k, int u, int v, int radius, float jump, Eigen::Vector3f& n) {
    return windowNormal(depth, detail::FastIntrinsics(k), u, v, radius, jump, n);
}

bool windowNormal(const cv::Mat& depth, const detail::FastIntrinsics& fk, int u, int v, int radius, float jump,
                  Eigen::Vector3f& n) {
    const int r = radius;
    if (r < 1 || u < r || v < r || u + r >= depth.cols || v + r >= depth.rows) return false;
    const float z = depth.ptr<float>(v)[u];
    if (!(z > 0)) return false;
    const float gate = jump * static_cast<float>(r);
    auto ok = [&](float zz) { return zz > 0 && std::abs(zz - z) < gate; };
    // Sobel-like: the x difference on rows v - r, v, v + r and the y difference on
    // columns u - r, u, u + r (12 neighbours, all needed).
    Eigen::Vector3f dx = Eigen::Vector3f::Zero(), dy = Eigen::Vector3f::Zero();
    for (int j = -r; j <= r; j += r) {
        const float zr = depth.ptr<float>(v + j)[u + r], zl = depth.ptr<float>(v + j)[u - r];
        const float zd = depth.ptr<float>(v + r)[u + j], zu = depth.ptr<float>(v - r)[u + j];
        if (!ok(zr) || !ok(zl) || !ok(zd) || !ok(zu)) return false;
        dx += fk.unproject(u + r, v + j, zr) - fk.unproject(u - r, v + j, zl);
        dy += fk.unproject(u + j, v + r, zd) - fk.unproject(u + j, v - r, zu);
    }
    Eigen::Vector3f c = dy.cross(dx);
    const float len2 = c.squaredNorm();
    if (!(len2 > 0)) return false;
    c *= 1.f / std::sqrt(len2);
    if (c.dot(fk.unproject(u, v, z)) > 0) c = -c;  // toward the camera
    n = c;
    return true;
}

bool windowDepthPoint(const cv::Mat& depth, const Intrinsics& k, int u, int v, int radius, float gate, Eigen::Vector3f& q) {
    return windowDepthPoint(depth, detail::FastIntrinsics(k), u, v, radius, gate, q);
}

bool windowDepthPoint(const cv::Mat& depth, const detail::FastIntrinsics& fk, int u, int v, int radius, float gate,
                      Eigen::Vector3f& q) {
    if (radius < 1 || u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return false;
    const float z = depth.ptr<float>(v)[u];
    if (!(z > 0)) return false;
    // Sum of the back-projected points: unproject is linear in z for a fixed pixel, so
    // sum z * ray(u, v) = (sum z (u - cx) / fx, sum z (v - cy) / fy, sum z).
    double sz = 0, szu = 0, szv = 0;
    int cnt = 0;
    for (int j = -radius; j <= radius; ++j) {
        const int y = v + j;
        if (y < 0 || y >= depth.rows) continue;
        const float* row = depth.ptr<float>(y);
        for (int i = -radius; i <= radius; ++i) {
            const int x = u + i;
            if (x < 0 || x >= depth.cols) continue;
            const float zz = row[x];
            if (!(zz > 0) || std::abs(zz - z) > gate) continue;
            sz += zz, szu += static_cast<double>(zz) * x, szv += static_cast<double>(zz) * y;
            ++cnt;
        }
    }
    if (cnt < 1) return false;
    const double inv = 1.0 / cnt;
    q = Eigen::Vector3f(static_cast<float>((szu - fk.cx * sz) * inv / fk.fx), static_cast<float>((szv - fk.cy * sz) * inv / fk.fy),
                        static_cast<float>(sz * inv));
    return true;
}

}  // namespace wrinkle::track_detail
