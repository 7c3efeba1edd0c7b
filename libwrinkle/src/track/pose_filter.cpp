#include "wrinkle/track/pose_filter.hpp"

#include <cmath>

namespace wrinkle {
namespace {

// Smoothing factor of an exponential filter with cutoff fc (Hz) at time step dt (s).
double alpha(double fc, double dt) {
    const double tau = 1.0 / (2.0 * M_PI * std::max(1e-6, fc));
    return 1.0 / (1.0 + tau / dt);
}

}  // namespace

Pose PoseFilter::filter(const Pose& raw, double t) {
    Eigen::Quaterniond q(raw.linear());
    q.normalize();
    if (!opt_.enabled || !initialized_) {
        initialized_ = true;
        lastT_ = t;
        t_ = raw.translation();
        dt_.setZero();
        q_ = q;
        w_ = 0;
        return raw;
    }
    double dt = t - lastT_;
    if (!(dt > 1e-6)) dt = 1.0 / 30.0;
    lastT_ = t;
    // Translation: speed estimate, adaptive cutoff, exponential step.
    const Eigen::Vector3d speed = (raw.translation() - t_) / dt;
    const double ad = alpha(opt_.derivativeCutoff, dt);
    dt_ = ad * speed + (1 - ad) * dt_;
    const double fcT = opt_.translationMinCutoff + opt_.translationBeta * dt_.norm() * 1000.0;
    const double aT = alpha(fcT, dt);
    t_ = aT * raw.translation() + (1 - aT) * t_;
    // Rotation: the same on the angle between the filtered and the raw quaternion.
    if (q.dot(q_) < 0) q.coeffs() = -q.coeffs();
    const double angle = q_.angularDistance(q);
    w_ = ad * (angle / dt) + (1 - ad) * w_;
    const double fcR = opt_.rotationMinCutoff + opt_.rotationBeta * w_ * 180.0 / M_PI;
    q_ = q_.slerp(alpha(fcR, dt), q).normalized();
    Pose out = Pose::Identity();
    out.linear() = q_.toRotationMatrix();
    out.translation() = t_;
    return out;
}

}  // namespace wrinkle
