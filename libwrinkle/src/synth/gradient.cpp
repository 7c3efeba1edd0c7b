// Sobel gradients of luminance and height (see synth/gradient.hpp for the scale).
#include "wrinkle/synth/gradient.hpp"

#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"

namespace wrinkle {
namespace {

// Y = 0.114 B + 0.587 G + 0.299 R in [0, 1]; the same definition as
// wrinkle::luminance() of detect/edge_points.hpp (kept local so that synth does
// not depend on detect).
cv::Mat luminanceOf(const cv::Mat& image) {
    if (image.empty()) throw InvalidInputError("gradientFromImage: empty image");
    const int depth = image.depth(), ch = image.channels();
    if (ch != 1 && ch != 3 && ch != 4)
        throw InvalidInputError("gradientFromImage: unsupported channel count " + std::to_string(ch));
    const double scale = depth == CV_8U ? 1.0 / 255.0 : depth == CV_16U ? 1.0 / 65535.0 : 1.0;
    cv::Mat f;
    image.convertTo(f, CV_MAKETYPE(CV_32F, ch), scale);
    if (!cv::checkRange(f)) throw InvalidInputError("gradientFromImage: image has NaN or infinite pixels");
    if (ch == 1) return f;
    std::vector<cv::Mat> p;
    cv::split(f, p);
    return 0.114f * p[0] + 0.587f * p[1] + 0.299f * p[2];
}

}  // namespace

void sobelGradient(const cv::Mat& plane, cv::Mat& gx, cv::Mat& gy) {
    if (plane.empty() || plane.channels() != 1) throw InvalidInputError("sobelGradient: need a single-channel image");
    cv::Mat f;
    plane.convertTo(f, CV_32F);
    // Fresh outputs: cv::Sobel would write into existing buffers of the right size,
    // and Exemplar copies share theirs (a relit copy overwrote the caller's set).
    gx = cv::Mat();
    gy = cv::Mat();
    cv::Sobel(f, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(f, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
}

cv::Mat gradientFromImage(const cv::Mat& image) {
    cv::Mat gx, gy, out;
    sobelGradient(luminanceOf(image), gx, gy);
    cv::merge(std::vector<cv::Mat>{gx, gy}, out);
    return out;
}

cv::Mat gradientFromHeight(const cv::Mat& heightMm) {
    if (heightMm.empty()) throw InvalidInputError("gradientFromHeight: empty height image");
    cv::Mat gx, gy, out;
    sobelGradient(heightMm, gx, gy);
    cv::merge(std::vector<cv::Mat>{gx, gy}, out);
    return out;
}

}  // namespace wrinkle
