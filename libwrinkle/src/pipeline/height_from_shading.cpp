// Scale of the synthesized height from the photo's shading contrast.
#include "wrinkle/pipeline/height_from_shading.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

std::string ShadingScale::report() const {
    char b[200];
    std::snprintf(b, sizeof b, "%s %.2f (photo contrast %.4f, predicted %.4f, corr %.2f, %d px)",
                  estimated ? "scale" : "no scale estimate, kept", scale, photoContrast, heightContrast, correlation,
                  pixels);
    return b;
}

ShadingScale heightScaleFromShading(const cv::Mat& image, const cv::Mat& heightMm, const cv::Mat& mask,
                                    const cv::Mat& depthM, const cv::Mat& normals, const Intrinsics& k,
                                    const Light& light, double mmPerPixel, const ShadingScaleOptions& o) {
    const cv::Size size = heightMm.size();
    if (heightMm.type() != CV_32F || mask.type() != CV_8U || depthM.type() != CV_32F || normals.type() != CV_32FC3 ||
        mask.size() != size || depthM.size() != size || normals.size() != size || image.size() != size)
        throw InvalidInputError("heightScaleFromShading: height CV_32F, mask CV_8U, depth CV_32F, normals CV_32FC3 and "
                                "the image must have one size");
    if (!(mmPerPixel > 0) || !(o.highPassMm > 0) || !(o.lowPassMm >= 0) || !(o.minScale > 0) || !(o.maxScale >= o.minScale))
        throw InvalidInputError("heightScaleFromShading: pitch, high-pass sigma and scale bounds must be > 0");
    ShadingScale out;
    const cv::Mat lum = image.type() == CV_32F ? image : luminance(image);
    const double sigma = std::max(0.5, o.highPassMm / mmPerPixel);
    const double a = std::clamp(light.ambient, 0.0, 0.95);
    const Eigen::Vector3d l = light.direction.normalized();

    // photo: relative contrast against its own low-pass
    cv::Mat low;
    cv::GaussianBlur(lum, low, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
    // prediction: the relative shading change of the height on the mesh's surface
    cv::Mat pred = cv::Mat::zeros(size, CV_32F);
    auto point = [&](int x, int y) {  // mm, camera frame
        const double z = 1000.0 * depthM.at<float>(y, x);
        return Eigen::Vector3d((x - k.cx) / k.fx * z, (y - k.cy) / k.fy * z, z);
    };
    for (int y = 1; y + 1 < size.height; ++y)
        for (int x = 1; x + 1 < size.width; ++x) {
            if (!mask.at<uchar>(y, x)) continue;
            if (!(depthM.at<float>(y, x - 1) > 0 && depthM.at<float>(y, x + 1) > 0 && depthM.at<float>(y - 1, x) > 0 &&
                  depthM.at<float>(y + 1, x) > 0))
                continue;
            Eigen::Matrix<double, 3, 2> J;
            J.col(0) = 0.5 * (point(x + 1, y) - point(x - 1, y));
            J.col(1) = 0.5 * (point(x, y + 1) - point(x, y - 1));
            const Eigen::Matrix2d G = J.transpose() * J;
            if (!(std::abs(G.determinant()) > 1e-12)) continue;
            const Eigen::Vector2d hd(0.5 * (heightMm.at<float>(y, x + 1) - heightMm.at<float>(y, x - 1)),
                                     0.5 * (heightMm.at<float>(y + 1, x) - heightMm.at<float>(y - 1, x)));
            const Eigen::Vector3d g = J * G.inverse() * hd;  // surface gradient of h (mm / mm)
            const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
            const double nl = std::max(0.05, double(nv[0]) * l.x() + double(nv[1]) * l.y() + double(nv[2]) * l.z());
            pred.at<float>(y, x) = float((1.0 - a) * -g.dot(l) / (a + (1.0 - a) * nl));
        }
    cv::Mat predLow;
    cv::GaussianBlur(pred, predLow, cv::Size(), sigma, sigma, cv::BORDER_CONSTANT);
    cv::Mat lumBand = lum, predBand = pred;
    const double fine = o.lowPassMm / mmPerPixel;
    if (fine >= 0.3) {
        cv::GaussianBlur(lum, lumBand, cv::Size(), fine, fine, cv::BORDER_REPLICATE);
        cv::GaussianBlur(pred, predBand, cv::Size(), fine, fine, cv::BORDER_CONSTANT);
    }
    double sp = 0, sq = 0, spp = 0, sqq = 0, spq = 0;
    int n = 0;
    for (int y = 1; y + 1 < size.height; ++y)
        for (int x = 1; x + 1 < size.width; ++x) {
            if (!mask.at<uchar>(y, x) || !(depthM.at<float>(y, x) > 0)) continue;
            const double lo = low.at<float>(y, x);
            if (!(lo > 1e-3)) continue;
            const double p = (lumBand.at<float>(y, x) - lo) / lo;
            const double q = predBand.at<float>(y, x) - predLow.at<float>(y, x);
            sp += p; sq += q; spp += p * p; sqq += q * q; spq += p * q;
            ++n;
        }
    out.pixels = n;
    if (n < std::max(2, o.minPixels)) return out;
    const double vp = std::max(0.0, spp / n - (sp / n) * (sp / n)), vq = std::max(0.0, sqq / n - (sq / n) * (sq / n));
    out.photoContrast = std::sqrt(vp);
    out.heightContrast = std::sqrt(vq);
    if (!(vp > 0) || !(vq > 0)) return out;
    out.correlation = (spq / n - (sp / n) * (sq / n)) / std::sqrt(vp * vq);
    if (!(out.correlation >= o.minCorrelation)) return out;
    out.scale = std::clamp(out.photoContrast / out.heightContrast, o.minScale, o.maxScale);
    out.estimated = true;
    return out;
}

}  // namespace wrinkle
