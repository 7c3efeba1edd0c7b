#include "wrinkle/exemplar/height_bake.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "geometry/detail_parallel.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/closest_point.hpp"

namespace wrinkle {

std::string HeightBakeResult::report() const {
    std::ostringstream s;
    s << "height bake: " << raster.width << "x" << raster.height << ", " << validTexels << " valid texels, h in ["
      << minMm << ", " << maxMm << "] mm, rms " << rmsMm << " mm";
    return s.str();
}

HeightBakeResult bakeHeight(const FaceMesh& detail, const FaceMesh& smooth, const HeightBakeOptions& opt,
                            const ProgressCallback& progress) {
    detail.validate("detail mesh");
    smooth.validate("smooth mesh");
    if (!detail.hasUvs()) throw InvalidInputError("detail mesh: no texture coordinates to bake heights into");
    if (!(opt.mmPerUnit > 0) || !std::isfinite(opt.mmPerUnit))
        throw InvalidInputError("height bake: mmPerUnit must be positive");
    if (!(opt.maxDistanceMm > 0)) throw InvalidInputError("height bake: maxDistanceMm must be positive");
    reportProgress(progress, "rasterize UVs", 0.0);
    HeightBakeResult res;
    UvRasterOptions ro;
    ro.threads = opt.threads;
    res.raster = rasterizeUv(detail, opt.width, opt.height, ro);
    reportProgress(progress, "closest points", 0.1);
    const MeshClosestPoint tree(smooth.vertices, smooth.triangles);
    const Eigen::MatrixX3d N = smooth.hasNormals() ? smooth.normals : computeVertexNormals(smooth.vertices, smooth.triangles);
    const bool hints = smooth.numTriangles() == detail.numTriangles();
    const double maxDist = opt.maxDistanceMm / opt.mmPerUnit;
    res.heightMm = cv::Mat(opt.height, opt.width, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    res.mask = cv::Mat(opt.height, opt.width, CV_8U, cv::Scalar(0));
    detail::parallelRanges(opt.height, opt.threads, [&](long long y0, long long y1) {
        for (long long y = y0; y < y1; ++y) {
            const int* tri = res.raster.triangle.ptr<int>(static_cast<int>(y));
            float* h = res.heightMm.ptr<float>(static_cast<int>(y));
            uchar* m = res.mask.ptr<uchar>(static_cast<int>(y));
            int prevHit = -1;
            for (int x = 0; x < opt.width; ++x) {
                const int f = tri[x];
                if (f < 0) continue;
                const Eigen::Vector3d p = res.raster.interpolate(detail.triangles, detail.vertices, x, static_cast<int>(y));
                // Hint: the same triangle of a shared-connectivity smooth mesh, else the previous texel's hit.
                const int hint = hints ? f : prevHit;
                const ClosestPointHit hit = tree.queryWithHint(p, hint, maxDist);
                if (!hit.found()) continue;
                prevHit = hit.triangle;
                Eigen::Vector3d n = Eigen::Vector3d::Zero();
                for (int k = 0; k < 3; ++k) n += hit.barycentric[k] * N.row(smooth.triangles(hit.triangle, k)).transpose();
                const double len = n.norm();
                if (!(len > 1e-12)) continue;
                h[x] = static_cast<float>((p - hit.point).dot(n / len) * opt.mmPerUnit);
                m[x] = 255;
            }
        }
    });
    double mn = std::numeric_limits<double>::infinity(), mx = -mn, ss = 0;
    int n = 0;
    for (int y = 0; y < opt.height; ++y) {
        const float* h = res.heightMm.ptr<float>(y);
        const uchar* m = res.mask.ptr<uchar>(y);
        for (int x = 0; x < opt.width; ++x)
            if (m[x]) {
                mn = std::min<double>(mn, h[x]);
                mx = std::max<double>(mx, h[x]);
                ss += double(h[x]) * h[x];
                ++n;
            }
    }
    res.validTexels = n;
    if (n > 0) {
        res.minMm = mn;
        res.maxMm = mx;
        res.rmsMm = std::sqrt(ss / n);
    }
    reportProgress(progress, "closest points", 1.0);
    return res;
}

namespace {
double medianOf(std::vector<float>& v) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    const size_t m = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + m, v.end());
    return v[m];
}
cv::Rect clampRect(const cv::Rect& r, const cv::Size& s) {
    return r.area() == 0 ? cv::Rect(0, 0, s.width, s.height) : (r & cv::Rect(0, 0, s.width, s.height));
}
}  // namespace

double TexelPitch::medianIsotropic(const cv::Rect& rect) const {
    const cv::Rect r = clampRect(rect, alongX.size());
    std::vector<float> v;
    for (int y = r.y; y < r.y + r.height; ++y)
        for (int x = r.x; x < r.x + r.width; ++x) {
            const float a = alongX.at<float>(y, x), b = alongY.at<float>(y, x);
            if (std::isfinite(a) && std::isfinite(b)) v.push_back(std::sqrt(a * b));
        }
    return medianOf(v);
}

Eigen::Vector2d TexelPitch::medianXY(const cv::Rect& rect) const {
    const cv::Rect r = clampRect(rect, alongX.size());
    std::vector<float> a, b;
    for (int y = r.y; y < r.y + r.height; ++y)
        for (int x = r.x; x < r.x + r.width; ++x) {
            const float px = alongX.at<float>(y, x), py = alongY.at<float>(y, x);
            if (std::isfinite(px) && std::isfinite(py)) {
                a.push_back(px);
                b.push_back(py);
            }
        }
    return {medianOf(a), medianOf(b)};
}

TexelPitch texelPitch(const FaceMesh& mesh, const UvRaster& raster, double mmPerUnit) {
    if (!mesh.hasUvs()) throw InvalidInputError("texel pitch: the mesh has no texture coordinates");
    const int nf = mesh.numTriangles();
    std::vector<float> px(nf, std::numeric_limits<float>::quiet_NaN()), py(nf, std::numeric_limits<float>::quiet_NaN());
    for (int f = 0; f < nf; ++f) {
        Eigen::Vector2d t[3];
        Eigen::Vector3d p[3];
        for (int k = 0; k < 3; ++k) {
            t[k] = uvToTexel(mesh.uvs.row(mesh.uvTriangles(f, k)).transpose(), raster.width, raster.height);
            p[k] = mesh.vertices.row(mesh.triangles(f, k)).transpose() * mmPerUnit;
        }
        Eigen::Matrix2d T;
        T.col(0) = t[1] - t[0];
        T.col(1) = t[2] - t[0];
        if (std::abs(T.determinant()) < 1e-12) continue;
        Eigen::Matrix<double, 3, 2> P;
        P.col(0) = p[1] - p[0];
        P.col(1) = p[2] - p[0];
        const Eigen::Matrix<double, 3, 2> J = P * T.inverse();  // d(position)/d(texel)
        px[f] = static_cast<float>(J.col(0).norm());
        py[f] = static_cast<float>(J.col(1).norm());
    }
    TexelPitch out;
    out.alongX = cv::Mat(raster.height, raster.width, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    out.alongY = out.alongX.clone();
    for (int y = 0; y < raster.height; ++y) {
        const int* tri = raster.triangle.ptr<int>(y);
        float* a = out.alongX.ptr<float>(y);
        float* b = out.alongY.ptr<float>(y);
        for (int x = 0; x < raster.width; ++x)
            if (tri[x] >= 0) {
                a[x] = px[tri[x]];
                b[x] = py[tri[x]];
            }
    }
    return out;
}

}  // namespace wrinkle
