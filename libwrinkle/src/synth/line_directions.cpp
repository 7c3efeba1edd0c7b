// Local line directions by the structure tensor, and smoothing along them.
#include "wrinkle/synth/line_directions.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

cv::Mat lineDirections(const cv::Mat& image, double gradientPx, double integratePx) {
    if (image.empty() || image.type() != CV_32F) throw InvalidInputError("lineDirections: need a non-empty CV_32F image");
    if (!(integratePx > 0)) throw InvalidInputError("lineDirections: the integration sigma must be > 0");
    cv::Mat f, gx, gy;  // (a fresh buffer: a header of `image` would blur the caller's pixels)
    if (gradientPx >= 0.3) cv::GaussianBlur(image, f, cv::Size(), gradientPx, gradientPx, cv::BORDER_REPLICATE);
    else f = image;
    cv::Sobel(f, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(f, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
    cv::Mat jxx = gx.mul(gx), jxy = gx.mul(gy), jyy = gy.mul(gy);
    for (cv::Mat* j : {&jxx, &jxy, &jyy}) cv::GaussianBlur(*j, *j, cv::Size(), integratePx, integratePx, cv::BORDER_REPLICATE);
    cv::Mat out(image.size(), CV_32FC3);
    for (int y = 0; y < image.rows; ++y)
        for (int x = 0; x < image.cols; ++x) {
            const double a = jxx.at<float>(y, x), b = jxy.at<float>(y, x), d = jyy.at<float>(y, x);
            const double tr = a + d;
            if (!(tr > 1e-20)) {
                out.at<cv::Vec3f>(y, x) = cv::Vec3f(1, 0, 0);
                continue;
            }
            // the gradient's dominant direction is at 0.5 atan2(2b, a - d); the line runs across it
            const double theta = 0.5 * std::atan2(2 * b, a - d) + 0.5 * M_PI;
            const double c = std::sqrt((a - d) * (a - d) + 4 * b * b) / tr;
            out.at<cv::Vec3f>(y, x) = cv::Vec3f(float(std::cos(theta)), float(std::sin(theta)), float(std::min(1.0, c * c)));
        }
    return out;
}

cv::Mat smoothAlongLines(const cv::Mat& image, const cv::Mat& directions, double sigmaPx) {
    if (image.empty() || (image.depth() != CV_8U && image.depth() != CV_32F) ||
        (image.channels() != 1 && image.channels() != 3))
        throw InvalidInputError("smoothAlongLines: need a CV_8U or CV_32F image with 1 or 3 channels");
    if (directions.type() != CV_32FC3 || directions.size() != image.size())
        throw InvalidInputError("smoothAlongLines: the directions must be CV_32FC3 of the image's size");
    if (!(sigmaPx >= 0.3)) return image.clone();
    const int ch = image.channels();
    cv::Mat f;
    image.convertTo(f, CV_MAKETYPE(CV_32F, ch));
    // samples every `step` px (at most 8 on each side: a wide sigma costs no more than sigma 3.2 px)
    const double step = std::max(1.0, 2.5 * sigmaPx / 8.0);
    const int reach = int(std::ceil(2.5 * sigmaPx / step));
    std::vector<float> w(size_t(reach) + 1);
    for (int i = 0; i <= reach; ++i) w[size_t(i)] = float(std::exp(-0.5 * (i * step) * (i * step) / (sigmaPx * sigmaPx)));
    const int W = f.cols, H = f.rows;
    const float* src = f.ptr<float>(0);
    auto sample = [&](double px, double py, float* acc, float wt) {  // bilinear, clamped to the image
        px = std::clamp(px, 0.0, double(W - 1));
        py = std::clamp(py, 0.0, double(H - 1));
        const int x0 = std::min(int(px), W - 2 < 0 ? 0 : W - 2), y0 = std::min(int(py), H - 2 < 0 ? 0 : H - 2);
        const int x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
        const float fx = float(px - x0), fy = float(py - y0);
        for (int c = 0; c < ch; ++c) {
            const float v00 = src[(size_t(y0) * W + x0) * ch + c], v01 = src[(size_t(y0) * W + x1) * ch + c];
            const float v10 = src[(size_t(y1) * W + x0) * ch + c], v11 = src[(size_t(y1) * W + x1) * ch + c];
            acc[c] += wt * ((1 - fy) * ((1 - fx) * v00 + fx * v01) + fy * ((1 - fx) * v10 + fx * v11));
        }
    };
    cv::Mat out(f.size(), f.type());
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const cv::Vec3f t = directions.at<cv::Vec3f>(y, x);
            const float* p = src + (size_t(y) * W + x) * ch;
            float* q = out.ptr<float>(y) + size_t(x) * ch;
            float acc[3] = {0, 0, 0};
            float sum = w[0];
            for (int c = 0; c < ch; ++c) acc[c] = w[0] * p[c];
            for (int i = 1; i <= reach; ++i) {
                sample(x + i * step * t[0], y + i * step * t[1], acc, w[size_t(i)]);
                sample(x - i * step * t[0], y - i * step * t[1], acc, w[size_t(i)]);
                sum += 2 * w[size_t(i)];
            }
            const float k = std::clamp(t[2], 0.0f, 1.0f);
            for (int c = 0; c < ch; ++c) q[c] = k * acc[c] / sum + (1 - k) * p[c];
        }
    cv::Mat res;
    out.convertTo(res, image.type());
    return res;
}

}  // namespace wrinkle
