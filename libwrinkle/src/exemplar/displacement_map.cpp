#include "wrinkle/exemplar/displacement_map.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string DisplacementHeight::report() const {
    std::ostringstream s;
    s << "displacement height: high-pass sigma " << sigmaPx << " px, h in [" << minMm << ", " << maxMm
      << "] mm (1st..99th percentile " << p01Mm << " .. " << p99Mm << "), rms " << rmsMm << " mm";
    return s.str();
}

DisplacementHeight heightFromDisplacementMap(const cv::Mat& map, const UvRaster& raster, const TexelPitch& pitch,
                                             const DisplacementMapOptions& opt) {
    if (map.empty()) throw InvalidInputError("displacement map: empty image");
    if (!(opt.scaleMm > 0) || !std::isfinite(opt.scaleMm))
        throw InvalidInputError("displacement map: the scale (mm per map unit) must be positive");
    if (opt.highPassMm < 0) throw InvalidInputError("displacement map: highPassMm must be >= 0");
    cv::Mat first;
    if (map.channels() > 1)
        cv::extractChannel(map, first, 0);
    else
        first = map;
    const double unit = first.depth() == CV_8U ? 1.0 / 255.0 : first.depth() == CV_16U ? 1.0 / 65535.0 : 1.0;
    cv::Mat d;
    first.convertTo(d, CV_32F, unit);
    const cv::Size size(raster.width, raster.height);
    if (d.size() != size)
        cv::resize(d, d, size, 0, 0, d.cols > size.width ? cv::INTER_AREA : cv::INTER_LINEAR);
    DisplacementHeight out;
    out.mask = raster.mask();
    cv::Mat m;
    out.mask.convertTo(m, CV_32F, 1.0 / 255.0);
    cv::Mat level;
    if (opt.highPassMm > 0) {
        const double p = pitch.medianIsotropic();
        if (!(p > 0)) throw InvalidInputError("displacement map: cannot measure the texel pitch (no valid texels)");
        out.sigmaPx = opt.highPassMm / p;
        // Masked (normalized) Gaussian: the mean over valid texels only, so UV borders do not bleed.
        cv::Mat num, den;
        cv::GaussianBlur(d.mul(m), num, cv::Size(), out.sigmaPx, out.sigmaPx, cv::BORDER_CONSTANT);
        cv::GaussianBlur(m, den, cv::Size(), out.sigmaPx, out.sigmaPx, cv::BORDER_CONSTANT);
        cv::divide(num, cv::max(den, 1e-6), level);
    } else {
        double z = opt.zeroLevel;
        if (z < 0) {
            std::vector<float> v;
            for (int y = 0; y < d.rows; ++y)
                for (int x = 0; x < d.cols; ++x)
                    if (out.mask.at<uchar>(y, x)) v.push_back(d.at<float>(y, x));
            if (v.empty()) throw InvalidInputError("displacement map: no valid texels");
            std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
            z = v[v.size() / 2];
        }
        out.zeroLevel = z;
        level = cv::Mat(d.size(), CV_32F, cv::Scalar(z));
    }
    out.heightMm = (d - level) * opt.scaleMm;
    out.heightMm.setTo(std::numeric_limits<float>::quiet_NaN(), out.mask == 0);
    std::vector<float> v;
    double ss = 0;
    for (int y = 0; y < d.rows; ++y)
        for (int x = 0; x < d.cols; ++x)
            if (out.mask.at<uchar>(y, x)) {
                const float h = out.heightMm.at<float>(y, x);
                v.push_back(h);
                ss += double(h) * h;
            }
    if (!v.empty()) {
        const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
        out.minMm = *mn;
        out.maxMm = *mx;
        const size_t lo = v.size() / 100, hi = v.size() - 1 - v.size() / 100;
        std::nth_element(v.begin(), v.begin() + lo, v.end());
        out.p01Mm = v[lo];
        std::nth_element(v.begin(), v.begin() + hi, v.end());
        out.p99Mm = v[hi];
        out.rmsMm = std::sqrt(ss / v.size());
    }
    return out;
}

std::string DisplacementScaleFit::report() const {
    std::ostringstream s;
    s << "displacement scale fit: " << scaleMm << " mm per map unit, slope correlation " << correlation << " over "
      << samples << " texels";
    return s.str();
}

namespace {
cv::Mat maskedHighPass(const cv::Mat& f, const cv::Mat& m, double sigma) {
    cv::Mat num, den, level;
    cv::GaussianBlur(f.mul(m), num, cv::Size(), sigma, sigma, cv::BORDER_CONSTANT);
    cv::GaussianBlur(m, den, cv::Size(), sigma, sigma, cv::BORDER_CONSTANT);
    cv::divide(num, cv::max(den, 1e-6), level);
    return f - level;
}
}  // namespace

DisplacementScaleFit estimateDisplacementScale(const cv::Mat& map, const cv::Mat& normalMap, const UvRaster& raster,
                                               const TexelPitch& pitch, double highPassMm, const cv::Rect& region) {
    if (map.empty() || normalMap.empty() || normalMap.channels() < 3)
        throw InvalidInputError("displacement scale fit: need a displacement map and a 3-channel normal map");
    const cv::Size size(raster.width, raster.height);
    cv::Mat d, n;
    cv::Mat first;
    if (map.channels() > 1)
        cv::extractChannel(map, first, 0);
    else
        first = map;
    first.convertTo(d, CV_32F, first.depth() == CV_8U ? 1.0 / 255.0 : first.depth() == CV_16U ? 1.0 / 65535.0 : 1.0);
    if (d.size() != size) cv::resize(d, d, size, 0, 0, d.cols > size.width ? cv::INTER_AREA : cv::INTER_LINEAR);
    normalMap.convertTo(n, CV_32FC3, normalMap.depth() == CV_8U ? 2.0 / 255.0 : 1.0, normalMap.depth() == CV_8U ? -1.0 : 0.0);
    if (n.size() != size) cv::resize(n, n, size, 0, 0, n.cols > size.width ? cv::INTER_AREA : cv::INTER_LINEAR);
    std::vector<cv::Mat> ch;
    cv::split(n, ch);  // B, G, R = normal z, bitangent, tangent
    cv::Mat slope;
    cv::divide(-ch[2], cv::max(ch[0], 0.2f), slope);
    cv::Mat m;
    cv::Mat mask = raster.mask();
    cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 2, cv::BORDER_CONSTANT, cv::Scalar(0));
    mask.convertTo(m, CV_32F, 1.0 / 255.0);
    const double p = pitch.medianIsotropic(region);
    if (!(p > 0)) throw InvalidInputError("displacement scale fit: no valid texels in the region");
    const double sigma = std::max(0.5, highPassMm / p);
    const cv::Mat dh = maskedHighPass(d, m, sigma), sh = maskedHighPass(slope, m, sigma);
    cv::Mat gx, gy;
    cv::Sobel(dh, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);  // map units per texel along x (+u)
    const cv::Rect r = region.area() > 0 ? (region & cv::Rect(0, 0, size.width, size.height)) : cv::Rect(0, 0, size.width, size.height);
    double sxx = 0, sxy = 0, syy = 0, sx = 0, sy = 0;
    int cnt = 0;
    for (int y = r.y; y < r.y + r.height; ++y)
        for (int x = r.x; x < r.x + r.width; ++x) {
            const float px = pitch.alongX.at<float>(y, x);
            if (!mask.at<uchar>(y, x) || !std::isfinite(px) || px <= 0) continue;
            const double g = gx.at<float>(y, x) / px, t = sh.at<float>(y, x);
            sxx += g * g;
            sxy += g * t;
            syy += t * t;
            sx += g;
            sy += t;
            ++cnt;
        }
    if (cnt < 100) throw InvalidInputError("displacement scale fit: too few valid texels in the region");
    DisplacementScaleFit fit;
    fit.samples = cnt;
    fit.scaleMm = sxy / std::max(1e-30, sxx);
    const double cov = sxy / cnt - sx / cnt * sy / cnt, vx = sxx / cnt - sx / cnt * sx / cnt, vy = syy / cnt - sy / cnt * sy / cnt;
    fit.correlation = cov / std::sqrt(std::max(1e-30, vx * vy));
    return fit;
}

}  // namespace wrinkle
