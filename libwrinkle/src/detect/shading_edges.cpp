// Lines that the unwrinkled face's shading explains.
#include "wrinkle/detect/shading_edges.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {

/// log of the Gaussian-smoothed image, 0 where it is not positive (and `known` 0 there).
cv::Mat smoothedLog(const cv::Mat& img, double sigma, cv::Mat& known) {
    cv::Mat valid = cv::Mat(img > 0);  // 255 / 0
    cv::Mat v, w;
    valid.convertTo(w, CV_32F, 1.0 / 255.0);
    cv::Mat masked = img.mul(w);
    // normalized convolution: unknown pixels do not pull their neighbours toward 0
    cv::GaussianBlur(masked, v, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
    cv::GaussianBlur(w, w, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
    cv::Mat out(img.size(), CV_32F, cv::Scalar(0));
    known = cv::Mat::zeros(img.size(), CV_8U);
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const float ww = w.at<float>(y, x), vv = v.at<float>(y, x);
            if (ww > 0.5f && vv > 1e-4f * ww && valid.at<uchar>(y, x)) {
                out.at<float>(y, x) = std::log(vv / ww);
                known.at<uchar>(y, x) = 1;
            }
        }
    return out;
}

}  // namespace

std::vector<double> lineShadingShares(const cv::Mat& image, const cv::Mat& shading, const std::vector<EdgeLine>& lines,
                                      double sigmaPx) {
    if (!(sigmaPx > 0)) throw InvalidInputError("lineShadingShares: sigma must be > 0");
    if (image.empty() || shading.type() != CV_32F || shading.size() != image.size())
        throw InvalidInputError("lineShadingShares: the shading must be CV_32F of the image's size");
    std::vector<double> shares(lines.size(), 0.0);
    // over the lines' box grown by the Gaussian's reach (OpenCV's kernel: 4 sigma) and the Hessian's pixel: the
    // same values as over the whole image, at a fraction of the cost on a large photo
    cv::Rect box;
    for (const auto& l : lines)
        for (const cv::Point& p : l.points) box |= cv::Rect(p.x, p.y, 1, 1);
    if (box.empty()) return shares;
    const int grow = int(std::ceil(4.0 * sigmaPx)) + 3;
    box = cv::Rect(box.x - grow, box.y - grow, box.width + 2 * grow, box.height + 2 * grow) & cv::Rect(0, 0, image.cols, image.rows);
    const cv::Mat lum = luminance(image(box));
    cv::Mat knownL, knownS;
    const cv::Mat lL = smoothedLog(lum, sigmaPx, knownL), lS = smoothedLog(shading(box).clone(), sigmaPx, knownS);
    const int W = box.width, H = box.height;
    auto hessian = [&](const cv::Mat& f, int x, int y, double& hxx, double& hyy, double& hxy) {
        const float c = f.at<float>(y, x);
        hxx = f.at<float>(y, x + 1) - 2.0 * c + f.at<float>(y, x - 1);
        hyy = f.at<float>(y + 1, x) - 2.0 * c + f.at<float>(y - 1, x);
        hxy = 0.25 * (f.at<float>(y + 1, x + 1) - f.at<float>(y + 1, x - 1) - f.at<float>(y - 1, x + 1) + f.at<float>(y - 1, x - 1));
    };
    auto known3 = [&](const cv::Mat& k, int x, int y) {
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
                if (!k.at<uchar>(y + dy, x + dx)) return false;
        return true;
    };
    for (size_t i = 0; i < lines.size(); ++i) {
        double num = 0, den = 0;
        for (const cv::Point& q : lines[i].points) {
            const cv::Point p = q - box.tl();
            if (p.x < 1 || p.y < 1 || p.x + 1 >= W || p.y + 1 >= H) continue;
            if (!known3(knownL, p.x, p.y) || !known3(knownS, p.x, p.y)) continue;
            double a, b, c;
            hessian(lL, p.x, p.y, a, b, c);
            // the eigenvalue of the larger magnitude and its eigenvector: the curvature across the line
            const double m = 0.5 * (a + b), d = std::sqrt(0.25 * (a - b) * (a - b) + c * c);
            const double l1 = m + d, l2 = m - d, cl = std::abs(l1) >= std::abs(l2) ? l1 : l2;
            double vx = c, vy = cl - a;
            if (std::abs(vx) + std::abs(vy) < 1e-12) {  // diagonal Hessian
                vx = std::abs(a) >= std::abs(b) ? 1.0 : 0.0;
                vy = 1.0 - vx;
            }
            const double nv = std::hypot(vx, vy);
            vx /= nv;
            vy /= nv;
            double sa, sb, sc;
            hessian(lS, p.x, p.y, sa, sb, sc);
            const double cs = vx * vx * sa + 2.0 * vx * vy * sc + vy * vy * sb;
            num += cl * cs;
            den += cl * cl;
        }
        shares[i] = den > 0 ? num / den : 0.0;
    }
    return shares;
}

}  // namespace wrinkle
