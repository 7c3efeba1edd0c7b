// Kinect-v1-like depth noise (Nguyen et al. 2012) and RGB noise.
#include "wrinkle/render/kinect_noise.hpp"

#include <algorithm>
#include <cmath>

#include "render/detail_random.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

double kinectAxialSigma(double z, double theta, const KinectNoiseOptions& o) {
    const double dz = z - o.axialOffsetM;
    double sigmaMm = o.axialBaseMm + o.axialQuadraticMm * dz * dz;
    if (o.angleTerm && theta > 0) {
        const double t = std::min(theta, 1.5);  // keep finite near 90 degrees
        const double g = t / (M_PI / 2 - t);
        sigmaMm += 0.1 / std::sqrt(std::max(z, 1e-3)) * g * g;
    }
    return sigmaMm * 1e-3;
}

double kinectQuantStep(double z, const KinectNoiseOptions& o) { return o.quantStepMmAt1m * 1e-3 * z * z; }

cv::Mat applyKinectNoise(const cv::Mat& depth, const cv::Mat& normals, const Intrinsics& K,
                         const KinectNoiseOptions& o, std::uint64_t seed) {
    if (depth.type() != CV_32F) throw InvalidInputError("applyKinectNoise: depth must be CV_32F metres");
    if (!normals.empty() && (normals.type() != CV_32FC3 || normals.size() != depth.size()))
        throw InvalidInputError("applyKinectNoise: normals must be CV_32FC3 of the depth's size");
    if (!(K.fx > 0) || !(K.fy > 0)) throw InvalidInputError("applyKinectNoise: bad intrinsics");
    if (o.quantize && !(o.quantStepMmAt1m > 0))
        throw InvalidInputError("applyKinectNoise: quantStepMmAt1m must be > 0");
    const int W = depth.cols, H = depth.rows;
    detail::Rng rng(seed);
    cv::Mat out(H, W, CV_32F, cv::Scalar(0));
    const int band = std::max(0, o.silhouetteBandPx);
    const double cosGrazing = std::cos(o.grazingAngleDeg * M_PI / 180.0);
    const double invStep = o.quantize ? 1.0 / (o.quantStepMmAt1m * 1e-3) : 0.0;  // disparity units per 1/m

    auto isEdge = [&](int x, int y, float z) {
        for (int dy = -band; dy <= band; ++dy)
            for (int dx = -band; dx <= band; ++dx) {
                const int xx = x + dx, yy = y + dy;
                if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
                const float zn = depth.at<float>(yy, xx);
                if (zn <= 0 || std::abs(zn - z) > o.depthEdgeM) return true;
            }
        return false;
    };

    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            int sx = x, sy = y;
            if (o.lateralSigmaPx > 0) {
                sx = std::clamp(x + static_cast<int>(std::lround(o.lateralSigmaPx * rng.normal())), 0, W - 1);
                sy = std::clamp(y + static_cast<int>(std::lround(o.lateralSigmaPx * rng.normal())), 0, H - 1);
            }
            const double u1 = rng.uniform(), u2 = rng.uniform(), g = rng.normal();
            const float z = depth.at<float>(sy, sx);
            if (!(z > 0) || z < o.minDepthM || z > o.maxDepthM) continue;
            double theta = 0;
            if (!normals.empty()) {
                const cv::Vec3f n = normals.at<cv::Vec3f>(sy, sx);
                const Eigen::Vector3d ray = Eigen::Vector3d((sx - K.cx) / K.fx, (sy - K.cy) / K.fy, 1.0).normalized();
                const double nn = std::sqrt(n.dot(n));
                const double c = nn > 0 ? std::abs(ray.x() * n[0] + ray.y() * n[1] + ray.z() * n[2]) / nn : 1.0;
                if (c < cosGrazing) continue;
                theta = std::acos(std::min(1.0, c));
            }
            if (band > 0 && o.silhouetteDropProb > 0 && u1 < o.silhouetteDropProb && isEdge(sx, sy, z)) continue;
            if (o.randomDropProb > 0 && u2 < o.randomDropProb) continue;
            const double sigma = kinectAxialSigma(z, theta, o);
            double zn;
            if (o.quantize) {
                const double q = kinectQuantStep(z, o);
                const double sg = std::sqrt(std::max(0.0, sigma * sigma - q * q / 12.0));
                zn = z + sg * g;
                const double d = std::round(invStep / zn);  // quantized disparity
                zn = d > 0 ? invStep / d : 0.0;
            } else {
                zn = z + sigma * g;
            }
            if (zn < o.minDepthM || zn > o.maxDepthM) continue;
            out.at<float>(y, x) = static_cast<float>(zn);
        }
    }
    return out;
}

cv::Mat applyRgbNoise(const cv::Mat& rgb, const RgbNoiseOptions& o, std::uint64_t seed) {
    if (rgb.type() != CV_8UC3) throw InvalidInputError("applyRgbNoise: image must be CV_8UC3");
    if (!(o.exposure >= 0) || !(o.gamma > 0)) throw InvalidInputError("applyRgbNoise: exposure >= 0 and gamma > 0 required");
    detail::Rng rng(seed);
    cv::Mat out(rgb.size(), CV_8UC3);
    const double invGamma = 1.0 / o.gamma;
    for (int y = 0; y < rgb.rows; ++y) {
        const auto* in = rgb.ptr<cv::Vec3b>(y);
        auto* po = out.ptr<cv::Vec3b>(y);
        for (int x = 0; x < rgb.cols; ++x)
            for (int c = 0; c < 3; ++c) {
                double v = std::min(1.0, in[x][c] / 255.0 * o.exposure);
                if (invGamma != 1.0) v = std::pow(v, invGamma);
                v *= 255.0;
                double s = o.sigma;
                if (o.shotNoise > 0) s = std::sqrt(s * s + o.shotNoise * o.shotNoise * v);
                if (s > 0) v += s * rng.normal();
                po[x][c] = cv::saturate_cast<uchar>(v);
            }
    }
    return out;
}

}  // namespace wrinkle
