// Private helper of the wrinkle maps: visit the texels whose centres lie in one UV
// triangle (uv_raster.hpp convention), with their barycentric weights. Used to bake
// only the triangles that carry wrinkles, without a full-size raster.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "wrinkle/geometry/uv_raster.hpp"

namespace wrinkle::detail {

/// Calls fn(x, y, l0, l1, l2, strict) for every texel of a `width` x `height` grid
/// whose centre is inside the triangle (a, b, c) in UV coordinates (strict = true),
/// or within `tol` texels of it (strict = false: closes cracks between neighbours and
/// along the mesh border; the weights are clamped and renormalized, so such a texel
/// should keep a value another triangle wrote strictly).
template <class Fn>
void forEachTexelInUvTriangle(const Eigen::Vector2d& ua, const Eigen::Vector2d& ub, const Eigen::Vector2d& uc, int width,
                              int height, double tol, Fn&& fn) {
    const Eigen::Vector2d a = uvToTexel(ua, width, height), b = uvToTexel(ub, width, height),
                          c = uvToTexel(uc, width, height);
    const double area2 = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (!(std::abs(area2) > 1e-12)) return;
    const int xs = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}) - tol)));
    const int xe = std::min(width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}) + tol)));
    const int ys = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}) - tol)));
    const int ye = std::min(height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}) + tol)));
    const double inv = 1.0 / area2, s = std::abs(area2);
    const double e0 = (c - b).norm(), e1 = (a - c).norm(), e2 = (b - a).norm();
    for (int y = ys; y <= ye; ++y)
        for (int x = xs; x <= xe; ++x) {
            const Eigen::Vector2d p(x, y);
            double l0 = ((b - p).x() * (c - p).y() - (b - p).y() * (c - p).x()) * inv;
            double l1 = ((c - p).x() * (a - p).y() - (c - p).y() * (a - p).x()) * inv;
            double l2 = 1.0 - l0 - l1;
            if (l0 * s / e0 < -tol || l1 * s / e1 < -tol || l2 * s / e2 < -tol) continue;
            const bool strict = l0 >= 0 && l1 >= 0 && l2 >= 0;
            l0 = std::max(0.0, l0), l1 = std::max(0.0, l1), l2 = std::max(0.0, l2);
            const double sum = l0 + l1 + l2;
            fn(x, y, l0 / sum, l1 / sum, l2 / sum, strict);
        }
}

}  // namespace wrinkle::detail
