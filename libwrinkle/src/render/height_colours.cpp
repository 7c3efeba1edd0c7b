#include "wrinkle/render/height_colours.hpp"

#include <algorithm>
#include <cmath>

#include "wrinkle/error.hpp"

namespace wrinkle {

cv::Mat heightColours(const cv::Mat& heightMm, double rangeMm) {
    if (heightMm.type() != CV_32FC1) throw InvalidInputError("heightColours: height must be CV_32F");
    if (!(rangeMm > 0) || !std::isfinite(rangeMm)) throw InvalidInputError("heightColours: range must be positive");
    const cv::Vec3d grey(200, 200, 200), blue(160, 40, 10), red(20, 30, 200);  // BGR
    cv::Mat out(heightMm.size(), CV_8UC3);
    for (int y = 0; y < heightMm.rows; ++y)
        for (int x = 0; x < heightMm.cols; ++x) {
            const float v = heightMm.at<float>(y, x);
            const double t = std::isfinite(v) ? std::clamp(double(v) / rangeMm, -1.0, 1.0) : 0.0;
            const cv::Vec3d c = t < 0 ? grey * (1 + t) + blue * (-t) : grey * (1 - t) + red * t;
            out.at<cv::Vec3b>(y, x) =
                cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]), cv::saturate_cast<uchar>(c[2]));
        }
    return out;
}

}  // namespace wrinkle
