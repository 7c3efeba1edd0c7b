#include "wrinkle/track/pose_filter.hpp"

#include <algorithm>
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
        omega_.setZero();
        return raw;
    }
    double dt = t - lastT_;
    if (!(dt > 1e-6)) dt = 1.0 / 30.0;
    lastT_ = t;
    if (opt_.kind == PoseFilterOptions::Kind::DoubleExponential) {
        const double a = std::clamp(opt_.levelGain, 1e-3, 1.0), b = std::clamp(opt_.trendGain, 0.0, 1.0);
        // Translation: level t_, trend dt_ (m/s).
        const Eigen::Vector3d predicted = t_ + dt_ * dt;
        const Eigen::Vector3d level = a * raw.translation() + (1 - a) * predicted;
        dt_ = b * (level - t_) / dt + (1 - b) * dt_;
        t_ = level;
        // Rotation: the same in the tangent space at the previous level.
        const Eigen::Quaterniond qp = (q_ * Eigen::Quaterniond(Eigen::AngleAxisd(omega_.norm() * dt,
                                           omega_.norm() > 0 ? Eigen::Vector3d(omega_.normalized()) : Eigen::Vector3d::UnitX())))
                                          .normalized();
        Eigen::Quaterniond dq = qp.conjugate() * q;
        if (dq.w() < 0) dq.coeffs() = -dq.coeffs();
        const Eigen::AngleAxisd e(dq);
        const Eigen::Quaterniond ql =
            (qp * Eigen::Quaterniond(Eigen::AngleAxisd(a * e.angle(), e.axis()))).normalized();
        const Eigen::AngleAxisd step(q_.conjugate() * ql);
        omega_ = b * (step.axis() * step.angle() / dt) + (1 - b) * omega_;
        q_ = ql;
        Pose out = Pose::Identity();
        out.linear() = q_.toRotationMatrix();
        out.translation() = t_;
        return out;
    }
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
