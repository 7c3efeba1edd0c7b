#include "wrinkle/capture/depth_points.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "wrinkle/error.hpp"

namespace wrinkle {
namespace {

inline Eigen::Vector3f backProject(const Intrinsics& k, int u, int v, float z) {
    return {static_cast<float>((u - k.cx) / k.fx) * z, static_cast<float>((v - k.cy) / k.fy) * z, z};
}

void checkDepth(const cv::Mat& depth, const Intrinsics& k, const char* what) {
    if (depth.empty() || depth.type() != CV_32FC1)
        throw InvalidInputError(std::string(what) + ": depth must be a non-empty CV_32FC1 image in metres");
    if (depth.cols != k.width || depth.rows != k.height)
        throw InvalidInputError(std::string(what) + ": depth is " + std::to_string(depth.cols) + "x" +
                                std::to_string(depth.rows) + " but the intrinsics are " + std::to_string(k.width) +
                                "x" + std::to_string(k.height));
}

}  // namespace

bool depthNormal(const cv::Mat& depth, const Intrinsics& k, int u, int v, Eigen::Vector3f& normal,
                 float maxDepthJump) {
    const int w = depth.cols, h = depth.rows;
    if (u < 0 || v < 0 || u >= w || v >= h) return false;
    const float* row = depth.ptr<float>(v);
    const float z = row[u];
    if (!(z > 0)) return false;
    auto ok = [&](float zz) { return zz > 0 && std::abs(zz - z) < maxDepthJump; };
    // Horizontal tangent.
    const float zl = u > 0 ? row[u - 1] : 0.f, zr = u + 1 < w ? row[u + 1] : 0.f;
    Eigen::Vector3f dx;
    if (ok(zl) && ok(zr)) dx = backProject(k, u + 1, v, zr) - backProject(k, u - 1, v, zl);
    else if (ok(zr)) dx = backProject(k, u + 1, v, zr) - backProject(k, u, v, z);
    else if (ok(zl)) dx = backProject(k, u, v, z) - backProject(k, u - 1, v, zl);
    else return false;
    const float zu = v > 0 ? depth.ptr<float>(v - 1)[u] : 0.f, zd = v + 1 < h ? depth.ptr<float>(v + 1)[u] : 0.f;
    Eigen::Vector3f dy;
    if (ok(zu) && ok(zd)) dy = backProject(k, u, v + 1, zd) - backProject(k, u, v - 1, zu);
    else if (ok(zd)) dy = backProject(k, u, v + 1, zd) - backProject(k, u, v, z);
    else if (ok(zu)) dy = backProject(k, u, v, z) - backProject(k, u, v - 1, zu);
    else return false;
    Eigen::Vector3f n = dy.cross(dx);  // x right, y down, z forward: dy x dx points to -z (the camera)
    const float len = n.norm();
    if (!(len > 0)) return false;
    n /= len;
    if (n.dot(backProject(k, u, v, z)) > 0) n = -n;
    normal = n;
    return true;
}

PointCloud depthToPoints(const cv::Mat& depth, const Intrinsics& k, const DepthToPointsOptions& o) {
    checkDepth(depth, k, "depthToPoints");
    if (o.stride < 1) throw InvalidInputError("depthToPoints: stride must be >= 1");
    cv::Rect roi = o.roi.area() > 0 ? (o.roi & cv::Rect(0, 0, depth.cols, depth.rows)) : cv::Rect(0, 0, depth.cols, depth.rows);
    std::vector<Eigen::Vector3f> pts, nrm;
    std::vector<Eigen::Vector2i> pix;
    for (int v = roi.y; v < roi.y + roi.height; v += o.stride) {
        const float* row = depth.ptr<float>(v);
        for (int u = roi.x; u < roi.x + roi.width; u += o.stride) {
            const float z = row[u];
            if (!(z >= o.minDepth && z <= o.maxDepth)) continue;
            Eigen::Vector3f n;
            if (!depthNormal(depth, k, u, v, n, static_cast<float>(o.maxDepthJump))) continue;
            pts.push_back(backProject(k, u, v, z));
            nrm.push_back(n);
            pix.emplace_back(u, v);
        }
    }
    PointCloud c;
    const int n = static_cast<int>(pts.size());
    c.points.resize(n, 3);
    c.normals.resize(n, 3);
    c.pixels.resize(n, 2);
    for (int i = 0; i < n; ++i) {
        c.points.row(i) = pts[i].cast<double>().transpose();
        c.normals.row(i) = nrm[i].cast<double>().transpose();
        c.pixels.row(i) = pix[i].transpose();
    }
    return c;
}

cv::Mat downsampleDepth(const cv::Mat& depth, float maxDepthJump) {
    if (depth.empty() || depth.type() != CV_32FC1)
        throw InvalidInputError("downsampleDepth: depth must be a non-empty CV_32FC1 image");
    const int w = (depth.cols + 1) / 2, h = (depth.rows + 1) / 2;
    cv::Mat out(h, w, CV_32F);  // every pixel is written below
    for (int y = 0; y < h; ++y) {
        float* o = out.ptr<float>(y);
        const float* r0 = depth.ptr<float>(2 * y);
        const float* r1 = 2 * y + 1 < depth.rows ? depth.ptr<float>(2 * y + 1) : nullptr;
        int x = 0;
#if defined(__SSE2__)
        // Four output pixels at a time where the whole 2x2 blocks lie in the image: the same
        // rule and the same sums as the scalar loop below (an excluded sample adds +0, which
        // leaves a sum of positive depths as it is; zmin over the valid samples, invalid ones as
        // +inf), so the same bits.
        if (r1) {
            const __m128 zero = _mm_setzero_ps(), inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
            const __m128 one = _mm_set1_ps(1.0f), jump = _mm_set1_ps(maxDepthJump);
            for (; 2 * x + 8 <= depth.cols; x += 4) {
                const __m128 a0 = _mm_loadu_ps(r0 + 2 * x), a1 = _mm_loadu_ps(r0 + 2 * x + 4);
                const __m128 b0 = _mm_loadu_ps(r1 + 2 * x), b1 = _mm_loadu_ps(r1 + 2 * x + 4);
                const __m128 s[4] = {_mm_shuffle_ps(a0, a1, _MM_SHUFFLE(2, 0, 2, 0)), _mm_shuffle_ps(a0, a1, _MM_SHUFFLE(3, 1, 3, 1)),
                                     _mm_shuffle_ps(b0, b1, _MM_SHUFFLE(2, 0, 2, 0)), _mm_shuffle_ps(b0, b1, _MM_SHUFFLE(3, 1, 3, 1))};
                __m128 valid[4], zmin = inf, any = zero;
                for (int i = 0; i < 4; ++i) {
                    valid[i] = _mm_cmpgt_ps(s[i], zero);  // false for NaN
                    zmin = _mm_min_ps(zmin, _mm_or_ps(_mm_and_ps(valid[i], s[i]), _mm_andnot_ps(valid[i], inf)));
                    any = _mm_or_ps(any, valid[i]);
                }
                __m128 sum = zero, cnt = zero;
                for (int i = 0; i < 4; ++i) {
                    const __m128 use = _mm_and_ps(valid[i], _mm_cmplt_ps(_mm_sub_ps(s[i], zmin), jump));
                    sum = _mm_add_ps(sum, _mm_and_ps(use, s[i]));
                    cnt = _mm_add_ps(cnt, _mm_and_ps(use, one));
                }
                _mm_storeu_ps(o + x, _mm_and_ps(any, _mm_div_ps(sum, cnt)));  // no valid sample: 0
            }
        }
#endif
        for (; x < w; ++x) {
            float s[4];
            int n = 0;
            auto take = [&](const float* r, int xx) {
                if (r && xx < depth.cols && r[xx] > 0) s[n++] = r[xx];
            };
            take(r0, 2 * x);
            take(r0, 2 * x + 1);
            take(r1, 2 * x);
            take(r1, 2 * x + 1);
            if (n == 0) {
                o[x] = 0;
                continue;
            }
            float zmin = s[0];
            for (int i = 1; i < n; ++i) zmin = std::min(zmin, s[i]);
            float sum = 0;
            int cnt = 0;
            for (int i = 0; i < n; ++i)
                if (s[i] - zmin < maxDepthJump) sum += s[i], ++cnt;
            o[x] = sum / cnt;
        }
    }
    return out;
}

PointCloud transformed(const PointCloud& cloud, const Pose& pose) {
    PointCloud c = cloud;
    c.points = (cloud.points * pose.linear().transpose()).rowwise() + pose.translation().transpose();
    if (cloud.normals.rows() == cloud.points.rows()) c.normals = cloud.normals * pose.linear().transpose();
    return c;
}

}  // namespace wrinkle
