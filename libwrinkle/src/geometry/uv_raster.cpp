#include "wrinkle/geometry/uv_raster.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/detail_parallel.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"

namespace wrinkle {

cv::Mat UvRaster::mask() const {
    cv::Mat m(height, width, CV_8U);
    for (int y = 0; y < height; ++y) {
        const int* t = triangle.ptr<int>(y);
        uchar* o = m.ptr<uchar>(y);
        for (int x = 0; x < width; ++x) o[x] = t[x] >= 0 ? 255 : 0;
    }
    return m;
}

int UvRaster::coveredTexels() const {
    int n = 0;
    for (int y = 0; y < height; ++y) {
        const int* t = triangle.ptr<int>(y);
        for (int x = 0; x < width; ++x) n += t[x] >= 0;
    }
    return n;
}

Eigen::Vector3d UvRaster::interpolate(const Eigen::MatrixX3i& triangles, const Eigen::MatrixX3d& perVertex, int x,
                                      int y) const {
    const int f = triangle.at<int>(y, x);
    const cv::Vec3f w = bary.at<cv::Vec3f>(y, x);
    return w[0] * perVertex.row(triangles(f, 0)).transpose() + w[1] * perVertex.row(triangles(f, 1)).transpose() +
           w[2] * perVertex.row(triangles(f, 2)).transpose();
}

UvRaster rasterizeUv(const FaceMesh& mesh, int width, int height, const UvRasterOptions& options) {
    if (!mesh.hasUvs()) throw InvalidInputError("UV rasterizer: the mesh has no texture coordinates");
    if (width <= 0 || height <= 0 || width > kMaxImageSide || height > kMaxImageSide)
        throw InvalidInputError("UV rasterizer: size " + std::to_string(width) + "x" + std::to_string(height) +
                                " is not in 1.." + std::to_string(kMaxImageSide));
    UvRaster r;
    r.width = width;
    r.height = height;
    r.triangle = cv::Mat(height, width, CV_32S, cv::Scalar(-1));
    r.bary = cv::Mat(height, width, CV_32FC3, cv::Scalar(0, 0, 0));
    const int nf = mesh.numTriangles();
    // Triangle corners in continuous texel coordinates (pixel centres at integers).
    std::vector<Eigen::Vector2d> P(3 * static_cast<size_t>(nf));
    for (int f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k) P[3 * f + k] = uvToTexel(mesh.uvs.row(mesh.uvTriangles(f, k)).transpose(), width, height);
    const double tol = std::max(0.0, options.edgeTolerance);

    // Row bands per thread; every thread visits the triangles in index order, so
    // "lowest index wins" holds independently of the thread count.
    const int threads = detail::resolveThreads(options.threads);
    const int bands = std::max(1, std::min(threads * 4, height));
    detail::parallelRanges(bands, threads, [&](long long b0, long long b1) {
        for (long long band = b0; band < b1; ++band) {
            const int y0 = static_cast<int>(band * height / bands), y1 = static_cast<int>((band + 1) * height / bands);
            for (int f = 0; f < nf; ++f) {
                const Eigen::Vector2d &a = P[3 * f], &b = P[3 * f + 1], &c = P[3 * f + 2];
                const double area2 = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
                if (!(std::abs(area2) > 1e-12)) continue;
                const double minY = std::min({a.y(), b.y(), c.y()}) - tol, maxY = std::max({a.y(), b.y(), c.y()}) + tol;
                const int ys = std::max(y0, static_cast<int>(std::ceil(minY)));
                const int ye = std::min(y1 - 1, static_cast<int>(std::floor(maxY)));
                if (ys > ye) continue;
                const double minX = std::min({a.x(), b.x(), c.x()}) - tol, maxX = std::max({a.x(), b.x(), c.x()}) + tol;
                const int xs = std::max(0, static_cast<int>(std::ceil(minX)));
                const int xe = std::min(width - 1, static_cast<int>(std::floor(maxX)));
                if (xs > xe) continue;
                const double inv = 1.0 / area2;
                // Distance (texels) of the point to each edge = l_i * |area2| / |edge_i|.
                const double e0 = (c - b).norm(), e1 = (a - c).norm(), e2 = (b - a).norm();
                for (int y = ys; y <= ye; ++y) {
                    int* tri = r.triangle.ptr<int>(y);
                    cv::Vec3f* bw = r.bary.ptr<cv::Vec3f>(y);
                    for (int x = xs; x <= xe; ++x) {
                        if (tri[x] >= 0) continue;
                        const Eigen::Vector2d p(x, y);
                        double l0 = ((b - p).x() * (c - p).y() - (b - p).y() * (c - p).x()) * inv;
                        double l1 = ((c - p).x() * (a - p).y() - (c - p).y() * (a - p).x()) * inv;
                        double l2 = 1.0 - l0 - l1;
                        const double s = std::abs(area2);
                        if (l0 * s / e0 < -tol || l1 * s / e1 < -tol || l2 * s / e2 < -tol) continue;
                        l0 = std::max(0.0, l0);
                        l1 = std::max(0.0, l1);
                        l2 = std::max(0.0, l2);
                        const double sum = l0 + l1 + l2;
                        tri[x] = f;
                        bw[x] = cv::Vec3f(static_cast<float>(l0 / sum), static_cast<float>(l1 / sum),
                                          static_cast<float>(l2 / sum));
                    }
                }
            }
        }
    });
    return r;
}

}  // namespace wrinkle
