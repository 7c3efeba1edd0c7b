// Paper 3.2 edge points: sign change of the gradient across p, with a threshold.
#include "wrinkle/detect/edge_points.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string EdgePointResult::report() const {
    std::ostringstream s;
    s << count << " edge points (" << strongCount << " strong), epsilon " << epsilon << " (gradient spread " << spread << ")";
    return s.str();
}

cv::Mat luminance(const cv::Mat& image) {
    if (image.empty()) throw InvalidInputError("luminance: empty image");
    const int depth = image.depth(), ch = image.channels();
    if (ch != 1 && ch != 3 && ch != 4)
        throw InvalidInputError("luminance: unsupported channel count " + std::to_string(ch) + " (need 1, 3 or 4)");
    double scale = 1.0;
    if (depth == CV_8U) scale = 1.0 / 255.0;
    else if (depth == CV_16U) scale = 1.0 / 65535.0;
    else if (depth == CV_32F) scale = 1.0;
    else throw InvalidInputError("luminance: unsupported pixel depth (need 8-bit, 16-bit or 32-bit float)");
    if (depth == CV_8U && ch >= 3) {
        // One pass for the common case (8-bit BGR / BGRA).
        cv::Mat lum(image.size(), CV_32F);
        const float wb = static_cast<float>(0.114 / 255.0), wg = static_cast<float>(0.587 / 255.0),
                    wr = static_cast<float>(0.299 / 255.0);
        for (int y = 0; y < image.rows; ++y) {
            const uchar* p = image.ptr<uchar>(y);
            float* o = lum.ptr<float>(y);
            for (int x = 0; x < image.cols; ++x, p += ch) o[x] = wb * p[0] + wg * p[1] + wr * p[2];
        }
        return lum;
    }
    cv::Mat f;
    image.convertTo(f, CV_MAKETYPE(CV_32F, ch), scale);
    if (depth == CV_32F && !cv::checkRange(f)) throw InvalidInputError("luminance: image has NaN or infinite pixels");
    cv::Mat lum;
    if (ch == 1) {
        lum = f;
    } else {
        std::vector<cv::Mat> planes;
        cv::split(f, planes);  // B, G, R (, A)
        lum = 0.114f * planes[0] + 0.587f * planes[1] + 0.299f * planes[2];
    }
    return lum;
}

namespace {

constexpr float kClipHigh = 0.985f, kClipLow = 0.015f;

// 1.4826 * median(|v - median(v)|), on at most ~1M samples.
double robustSpread(std::vector<float>& v) {
    if (v.empty()) return 0.0;
    auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    const float med = *mid;
    for (float& x : v) x = std::fabs(x - med);
    std::nth_element(v.begin(), mid, v.end());
    return 1.4826 * static_cast<double>(*mid);
}

}  // namespace

EdgePointResult detectEdgePoints(const cv::Mat& lum, const EdgePointOptions& options, const cv::Mat& roi) {
    if (lum.empty() || lum.type() != CV_32FC1) throw InvalidInputError("detectEdgePoints: luminance must be a non-empty CV_32FC1 image");
    if (!roi.empty() && (roi.size() != lum.size() || roi.type() != CV_8UC1))
        throw InvalidInputError("detectEdgePoints: region of interest must be CV_8UC1 of the image's size");
    if (!std::isfinite(options.epsilon) || !(options.epsilonSpreadFactor > 0) || !(options.smoothSigma >= 0) ||
        !(options.epsilonFloor >= 0))
        throw InvalidInputError("detectEdgePoints: epsilon, epsilonSpreadFactor, epsilonFloor and smoothSigma must be finite, factor > 0");
    EdgePointResult r;
    const int W = lum.cols, H = lum.rows;
    r.edges = cv::Mat::zeros(lum.size(), CV_8U);
    r.strength = cv::Mat::zeros(lum.size(), CV_32F);
    if (W < 3 || H < 3) {
        r.epsilon = options.epsilon > 0 ? options.epsilon : options.epsilonFloor;
        return r;
    }
    cv::Mat L = lum;
    if (options.smoothSigma > 0) cv::GaussianBlur(lum, L, cv::Size(0, 0), options.smoothSigma, options.smoothSigma, cv::BORDER_REPLICATE);

    // Central-difference gradients; 0 on the border rows/columns.
    cv::Mat gx = cv::Mat::zeros(L.size(), CV_32F), gy = cv::Mat::zeros(L.size(), CV_32F);
    for (int y = 0; y < H; ++y) {
        const float* l = L.ptr<float>(y);
        float* ox = gx.ptr<float>(y);
        for (int x = 1; x + 1 < W; ++x) ox[x] = 0.5f * (l[x + 1] - l[x - 1]);
    }
    for (int y = 1; y + 1 < H; ++y) {
        const float* up = L.ptr<float>(y - 1);
        const float* dn = L.ptr<float>(y + 1);
        float* oy = gy.ptr<float>(y);
        for (int x = 0; x < W; ++x) oy[x] = 0.5f * (dn[x] - up[x]);
    }

    // Gradient spread inside the ROI (both components pooled), subsampled to ~1M values.
    const long long total = static_cast<long long>(W) * H;
    auto spreadIn = [&](const cv::Rect& area, int step) {
        std::vector<float> samples;
        samples.reserve(static_cast<size_t>(2 * area.area() / step + 2));
        long long k = 0, clipped = 0;
        for (int y = std::max(1, area.y); y < std::min(H - 1, area.y + area.height); ++y) {
            const uchar* m = roi.empty() ? nullptr : roi.ptr<uchar>(y);
            const float* a = gx.ptr<float>(y);
            const float* b = gy.ptr<float>(y);
            const float* raw = lum.ptr<float>(y);
            for (int x = std::max(1, area.x); x < std::min(W - 1, area.x + area.width); ++x, ++k) {
                if (k % step) continue;
                if (m && !m[x]) continue;
                // Clipped pixels (over- or under-exposed) carry no gradient: leave them out of the spread.
                if (raw[x] >= kClipHigh || raw[x] <= kClipLow) {
                    ++clipped;
                    continue;
                }
                samples.push_back(a[x]);
                samples.push_back(b[x]);
            }
        }
        const long long n = static_cast<long long>(samples.size() / 2);
        // Tiles that are partly clipped: the unclipped rest is mostly furrows and
        // edges, whose spread is no measure of the skin's; report no samples then.
        if (clipped > (n + clipped) / 10) return std::make_pair(robustSpread(samples), 0LL);
        return std::make_pair(robustSpread(samples), n);
    };
    r.spread = spreadIn(cv::Rect(0, 0, W, H), static_cast<int>(std::max<long long>(1, total / 500000))).first;
    r.epsilon = options.epsilon > 0 ? options.epsilon
                                    : std::max(options.epsilonFloor, options.epsilonSpreadFactor * r.spread);
    if (!(options.hysteresis > 0 && options.hysteresis <= 1))
        throw InvalidInputError("detectEdgePoints: hysteresis must be in (0, 1]");
    if (!(options.localWindow >= 0) || !std::isfinite(options.localWindow) || !(options.localMinShare >= 0) ||
        !std::isfinite(options.localMinShare))
        throw InvalidInputError("detectEdgePoints: localWindow and localMinShare must be finite and >= 0");
    // Per-pixel epsilon: the global one, or factor x local spread (tiles, bilinear between centres).
    cv::Mat epsMap;
    if (options.localWindow > 0 && options.epsilon <= 0) {
        const int T = std::max(8, static_cast<int>(std::lround(options.localWindow)));
        const int nx = (W + T - 1) / T, ny = (H + T - 1) / T;
        cv::Mat grid(ny, nx, CV_32F);
        for (int ty = 0; ty < ny; ++ty)
            for (int tx = 0; tx < nx; ++tx) {
                const auto [sp, n] = spreadIn(cv::Rect(tx * T, ty * T, T, T), 1);
                // Too few ROI pixels or partly clipped: use the global spread.
                const double local = n >= static_cast<long long>(T) * T / 8 ? sp : r.spread;
                grid.at<float>(ty, tx) = static_cast<float>(
                    std::max(options.epsilonFloor, options.epsilonSpreadFactor * std::max(local, options.localMinShare * r.spread)));
            }
        cv::Mat big;
        cv::resize(grid, big, cv::Size(nx * T, ny * T), 0, 0, cv::INTER_LINEAR);
        epsMap = big(cv::Rect(0, 0, W, H)).clone();
        r.epsilonMap = epsMap;
    }
    const float weakShare = static_cast<float>(options.hysteresis);
    const float globalStrong = static_cast<float>(r.epsilon);
    cv::Mat strongMask = cv::Mat::zeros(lum.size(), CV_8U);  // points above epsilon itself

    for (int y = 1; y + 1 < H; ++y) {
        const float* a = gx.ptr<float>(y);
        const float* up = gy.ptr<float>(y - 1);
        const float* dn = gy.ptr<float>(y + 1);
        const uchar* m = roi.empty() ? nullptr : roi.ptr<uchar>(y);
        const float* em = epsMap.empty() ? nullptr : epsMap.ptr<float>(y);
        uchar* e = r.edges.ptr<uchar>(y);
        uchar* sm = strongMask.ptr<uchar>(y);
        float* s = r.strength.ptr<float>(y);
        for (int x = 1; x + 1 < W; ++x) {
            if (m && !m[x]) continue;
            const float strong = em ? em[x] : globalStrong;
            const float eps = weakShare * strong;
            float best = 0.f;
            uchar code = 0;
            // x rule: gradients at (x-1, y) and (x+1, y); both are interior only when 2 <= x <= W-3.
            if (x >= 2 && x + 2 < W) {
                const float g1 = a[x - 1], g2 = a[x + 1];
                const float d = std::fabs(g2 - g1);
                if (g1 * g2 < 0.f && d > eps) { code |= 1; best = d; }
            }
            if (y >= 2 && y + 2 < H) {
                const float g1 = up[x], g2 = dn[x];
                const float d = std::fabs(g2 - g1);
                if (g1 * g2 < 0.f && d > eps) { code |= 2; best = std::max(best, d); }
            }
            if (code) {
                e[x] = code;
                s[x] = best;
                ++r.count;
                if (best > strong) {
                    ++r.strongCount;
                    sm[x] = 1;
                }
            }
        }
    }
    if (options.hysteresis < 1 && r.count > r.strongCount) {
        // Keep weak points only in 8-connected groups that contain a strong point.
        cv::Mat labels;
        const int n = cv::connectedComponents(r.edges != 0, labels, 8, CV_32S);
        std::vector<uchar> hasStrong(static_cast<size_t>(n), 0);
        for (int y = 0; y < H; ++y) {
            const int* l = labels.ptr<int>(y);
            const uchar* sm = strongMask.ptr<uchar>(y);
            for (int x = 0; x < W; ++x)
                if (l[x] > 0 && sm[x]) hasStrong[static_cast<size_t>(l[x])] = 1;
        }
        r.count = 0;
        for (int y = 0; y < H; ++y) {
            const int* l = labels.ptr<int>(y);
            uchar* e = r.edges.ptr<uchar>(y);
            float* s = r.strength.ptr<float>(y);
            for (int x = 0; x < W; ++x) {
                if (l[x] > 0 && !hasStrong[static_cast<size_t>(l[x])]) {
                    e[x] = 0;
                    s[x] = 0.f;
                } else if (e[x]) {
                    ++r.count;
                }
            }
        }
    }
    return r;
}

}  // namespace wrinkle
