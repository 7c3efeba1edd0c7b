// Analytic ray-cast depth images for capture/registration/track tests: spheres in
// front of a plane, with exact geometry (no mesh, no rasterizer).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "wrinkle/camera.hpp"

namespace wrinkle::test {

struct Sphere {
    Eigen::Vector3d c;
    double r;
};

/// Spheres and a plane n.x = d, all in a "scene" frame placed by `pose` (scene -> camera).
struct AnalyticScene {
    std::vector<Sphere> spheres;
    Eigen::Vector3d planeNormal{0, 0, -1};  // facing the camera
    double planeOffset = -0.9;              // n.x = offset  (z = 0.9 m)
    bool withPlane = true;

    /// A head-sized cluster: a big "face" sphere with nose/cheek bumps at ~0.7 m.
    static AnalyticScene faceLike() {
        AnalyticScene s;
        s.spheres = {{{0, 0, 0.75}, 0.09}, {{0, 0.01, 0.655}, 0.02}, {{-0.04, -0.035, 0.68}, 0.018},
                     {{0.045, -0.03, 0.685}, 0.015}, {{0.0, 0.055, 0.685}, 0.025}};
        return s;
    }

    /// Depth (metres along z) of the scene moved by `pose`, seen by `k`; optional noise (m, std).
    cv::Mat render(const Intrinsics& k, const Pose& pose = Pose::Identity(), double noise = 0.0,
                   unsigned seed = 1) const {
        cv::Mat d(k.height, k.width, CV_32F, cv::Scalar(0));
        std::mt19937 rng(seed);
        std::normal_distribution<double> g(0.0, 1.0);
        std::vector<Sphere> sp;
        for (const auto& s : spheres) sp.push_back({pose * s.c, s.r});
        const Eigen::Vector3d pn = pose.linear() * planeNormal;
        const double po = planeOffset + pn.dot(pose.translation());
        for (int v = 0; v < k.height; ++v)
            for (int u = 0; u < k.width; ++u) {
                const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);  // z = 1
                double best = 1e30;
                for (const auto& s : sp) {
                    // |t ray - c|^2 = r^2
                    const double a = ray.squaredNorm(), b = -2 * ray.dot(s.c), c = s.c.squaredNorm() - s.r * s.r;
                    const double disc = b * b - 4 * a * c;
                    if (disc < 0) continue;
                    const double t = (-b - std::sqrt(disc)) / (2 * a);
                    if (t > 0 && t < best) best = t;
                }
                if (withPlane) {
                    const double den = pn.dot(ray);
                    if (std::abs(den) > 1e-9) {
                        const double t = po / den;
                        if (t > 0 && t < best) best = t;
                    }
                }
                if (best < 1e29) d.at<float>(v, u) = static_cast<float>(best + (noise > 0 ? noise * g(rng) : 0.0));
            }
        return d;
    }
};

/// A rigid motion about a pivot: rotation `deg` about `axis` through `pivot`, then `t`.
inline Pose motionAbout(const Eigen::Vector3d& pivot, const Eigen::Vector3d& axis, double deg,
                        const Eigen::Vector3d& t) {
    Pose p = Pose::Identity();
    p.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
    p.translation() = pivot - p.linear() * pivot + t;
    return p;
}

}  // namespace wrinkle::test
