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

}  // namespace wrinkle
