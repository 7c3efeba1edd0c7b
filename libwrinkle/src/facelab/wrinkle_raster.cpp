// Furrow rasterization shared by the wrinkle fields and the skin patches.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facelab/detail_wrinkle_raster.hpp"

namespace wrinkle::detail {

bool rasterFurrow(cv::Mat& layer, cv::Mat& mask, const PixelToMm& map, const std::vector<Eigen::Vector2d>& mm,
                  double depthMm, double widthMm, double sharpness, Wrinkle& record) {
    if (mm.size() < 2) return false;
    const double p = std::max(0.5, sharpness);
    const double sigma = 0.5 * widthMm / std::pow(2.0 * std::log(2.0), 1.0 / p);
    const double reach = sigma * std::pow(2.0 * std::log(100.0), 1.0 / p);  // |h| = 1 % of depth
    std::vector<double> arc(mm.size(), 0.0);
    for (size_t i = 1; i < mm.size(); ++i) arc[i] = arc[i - 1] + (mm[i] - mm[i - 1]).norm();
    const double L = arc.back();
    if (!(L > 0)) return false;
    record.depthMm = depthMm;
    record.widthMm = widthMm;
    record.lengthMm = L;
    record.polyline.clear();
    const Eigen::Matrix2d Ainv = map.A.inverse();
    double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
    for (const auto& q : mm) {
        const Eigen::Vector2d px = Ainv * (q - map.b);
        record.polyline.push_back(px);
        x0 = std::min(x0, px.x()), x1 = std::max(x1, px.x()), y0 = std::min(y0, px.y()), y1 = std::max(y1, px.y());
    }
    // Reach in pixels along each image axis.
    const double rx = reach * Ainv.row(0).cwiseAbs().sum(), ry = reach * Ainv.row(1).cwiseAbs().sum();
    const int bx0 = std::max(0, static_cast<int>(std::floor(x0 - rx))), bx1 = std::min(layer.cols - 1, static_cast<int>(std::ceil(x1 + rx)));
    const int by0 = std::max(0, static_cast<int>(std::floor(y0 - ry))), by1 = std::min(layer.rows - 1, static_cast<int>(std::ceil(y1 + ry)));
    if (bx0 > bx1 || by0 > by1) return false;
    const double taperLen = 0.2 * L;
    int minX = layer.cols, minY = layer.rows, maxX = -1, maxY = -1;
    for (int y = by0; y <= by1; ++y) {
        float* row = layer.ptr<float>(y);
        uchar* mrow = mask.ptr<uchar>(y);
        for (int x = bx0; x <= bx1; ++x) {
            const Eigen::Vector2d q = map.toMm(x, y);
            double best = 1e30, bestS = 0;
            for (size_t i = 0; i + 1 < mm.size(); ++i) {
                const Eigen::Vector2d e = mm[i + 1] - mm[i];
                const double len2 = e.squaredNorm();
                double t = len2 > 0 ? (q - mm[i]).dot(e) / len2 : 0.0;
                t = std::clamp(t, 0.0, 1.0);
                const double d2 = (mm[i] + t * e - q).squaredNorm();
                if (d2 < best) {
                    best = d2;
                    bestS = arc[i] + t * (arc[i + 1] - arc[i]);
                }
            }
            const double d = std::sqrt(best);
            if (d > reach) continue;
            const double a = std::clamp(bestS / taperLen, 0.0, 1.0), b = std::clamp((L - bestS) / taperLen, 0.0, 1.0);
            const double taper = a * a * (3 - 2 * a) * b * b * (3 - 2 * b);
            const double h = -depthMm * taper * std::exp(-0.5 * std::pow(d / sigma, p));
            if (h < row[x]) row[x] = static_cast<float>(h);
            if (-h > 0.01 * depthMm) {
                minX = std::min(minX, x), maxX = std::max(maxX, x), minY = std::min(minY, y), maxY = std::max(maxY, y);
            }
            if (-h > 0.1 * depthMm) mrow[x] = 255;
        }
    }
    if (maxX < 0) return false;
    record.box = cv::Rect(minX, minY, maxX - minX + 1, maxY - minY + 1);
    return true;
}

cv::Mat poreNoise(cv::Size size, double amplitudeMm, Rng& rng) {
    cv::Mat n(size, CV_32F);
    for (int y = 0; y < size.height; ++y) {
        float* r = n.ptr<float>(y);
        for (int x = 0; x < size.width; ++x) r[x] = static_cast<float>(rng.normal());
    }
    if (amplitudeMm <= 0) return cv::Mat(size, CV_32F, cv::Scalar(0));
    cv::GaussianBlur(n, n, cv::Size(0, 0), 1.0, 1.0, cv::BORDER_REFLECT);
    cv::Scalar mean, sd;
    cv::meanStdDev(n, mean, sd);
    n = (n - mean[0]) * (amplitudeMm / std::max(sd[0], 1e-12));
    return n;
}

std::vector<Eigen::Vector2d> bezier(const Eigen::Vector2d& a, const Eigen::Vector2d& c, const Eigen::Vector2d& b) {
    const double approx = (c - a).norm() + (b - c).norm();
    const int n = std::max(2, static_cast<int>(std::ceil(approx / 0.5)));
    std::vector<Eigen::Vector2d> out;
    for (int i = 0; i <= n; ++i) {
        const double t = static_cast<double>(i) / n;
        out.push_back((1 - t) * (1 - t) * a + 2 * (1 - t) * t * c + t * t * b);
    }
    return out;
}

}  // namespace wrinkle::detail
