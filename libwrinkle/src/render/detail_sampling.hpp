// Private helpers of the renderer: bilinear sampling of UV-space images.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

namespace wrinkle::detail {

/// Bilinear lookup of a CV_32F image at continuous pixel (px, py), clamped at the border.
inline float bilinear(const cv::Mat& img, double px, double py) {
    px = std::clamp(px, 0.0, img.cols - 1.0);
    py = std::clamp(py, 0.0, img.rows - 1.0);
    const int x0 = std::min(static_cast<int>(px), img.cols - 2 < 0 ? 0 : img.cols - 2);
    const int y0 = std::min(static_cast<int>(py), img.rows - 2 < 0 ? 0 : img.rows - 2);
    const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
    const float fx = static_cast<float>(px - x0), fy = static_cast<float>(py - y0);
    const float* r0 = img.ptr<float>(y0);
    const float* r1 = img.ptr<float>(y1);
    return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
}

/// UV (u right, v up, [0,1]) to continuous pixel coordinates of a cols x rows image.
inline void uvToPixel(double u, double v, int cols, int rows, double& px, double& py) {
    px = u * cols - 0.5;
    py = (1.0 - v) * rows - 0.5;
}

/// Bilinear BGR in [0,1] of a CV_8UC3 texture at UV (u, v).
inline Eigen::Vector3d sampleBgr(const cv::Mat& tex, double u, double v) {
    double px, py;
    uvToPixel(u, v, tex.cols, tex.rows, px, py);
    px = std::clamp(px, 0.0, tex.cols - 1.0);
    py = std::clamp(py, 0.0, tex.rows - 1.0);
    const int x0 = static_cast<int>(px), y0 = static_cast<int>(py);
    const int x1 = std::min(x0 + 1, tex.cols - 1), y1 = std::min(y0 + 1, tex.rows - 1);
    const double fx = px - x0, fy = py - y0;
    const cv::Vec3b a = tex.at<cv::Vec3b>(y0, x0), b = tex.at<cv::Vec3b>(y0, x1);
    const cv::Vec3b c = tex.at<cv::Vec3b>(y1, x0), d = tex.at<cv::Vec3b>(y1, x1);
    Eigen::Vector3d out;
    for (int k = 0; k < 3; ++k)
        out[k] = ((1 - fy) * ((1 - fx) * a[k] + fx * b[k]) + fy * ((1 - fx) * c[k] + fx * d[k])) / 255.0;
    return out;
}

/// A UV height map (mm) with its derivatives per UV unit, for bump shading.
class HeightGradient {
public:
    HeightGradient() = default;
    explicit HeightGradient(const cv::Mat& heightMm) : h_(heightMm) {
        hu_ = cv::Mat(h_.size(), CV_32F, cv::Scalar(0));
        hv_ = cv::Mat(h_.size(), CV_32F, cv::Scalar(0));
        const int W = h_.cols, H = h_.rows;
        for (int y = 0; y < H; ++y) {
            const float* r = h_.ptr<float>(y);
            const float* up = h_.ptr<float>(std::max(0, y - 1));
            const float* dn = h_.ptr<float>(std::min(H - 1, y + 1));
            const float dyScale = (y == 0 || y == H - 1) ? 1.0f : 0.5f;
            float* u = hu_.ptr<float>(y);
            float* v = hv_.ptr<float>(y);
            for (int x = 0; x < W; ++x) {
                const int xl = std::max(0, x - 1), xr = std::min(W - 1, x + 1);
                const float dxScale = (xr - xl) == 2 ? 0.5f : 1.0f;
                u[x] = (r[xr] - r[xl]) * dxScale * W;          // dh/du: one column = 1/W in u
                v[x] = -(dn[x] - up[x]) * dyScale * H;         // dh/dv: v grows upward, rows downward
            }
        }
    }
    /// Height (mm) and dh/du, dh/dv (mm per UV unit) at UV (u, v).
    void sample(double u, double v, double& h, double& hu, double& hv) const {
        double px, py;
        uvToPixel(u, v, h_.cols, h_.rows, px, py);
        h = bilinear(h_, px, py);
        hu = bilinear(hu_, px, py);
        hv = bilinear(hv_, px, py);
    }

private:
    cv::Mat h_, hu_, hv_;
};

}  // namespace wrinkle::detail
