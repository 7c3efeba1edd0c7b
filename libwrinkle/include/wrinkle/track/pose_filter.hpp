/// \file track/pose_filter.hpp
/// Temporal filtering of the tracked head pose (paper 4.1: "we also filter the
/// computed rotations (represented by quaternion) and translations"). Two kinds:
/// - one-euro (Casiez, Roussel, Vogel, CHI 2012) on the translation and on the
///   rotation (quaternion slerp): smooths jitter at rest, its cutoff rises with
///   speed so fast turns lag little (but a steady turn still lags a little);
/// - double exponential (Holt; LaViola 2003 "Double exponential smoothing"): level
///   + trend, in the rotation's tangent space for quaternions; no steady-state lag
///   on constant-velocity motion, at the price of some overshoot when motion stops.
#pragma once

#include <string>

#include "wrinkle/camera.hpp"

namespace wrinkle {

/// Options of PoseFilter. Cutoffs in Hz; the speed coefficients make the cutoff
/// fc = minCutoff + beta * speed (speed in mm/s or deg/s of the filtered signal).
struct PoseFilterOptions {
    enum class Kind { OneEuro, DoubleExponential };
    bool enabled = true;
    Kind kind = Kind::DoubleExponential;
    double levelGain = 0.85;            ///< double exponential: weight of the new sample in the level (0..1]
    double trendGain = 0.5;             ///< double exponential: weight of the new slope in the trend (0..1]
    double translationMinCutoff = 3.0;  ///< Hz at rest
    double translationBeta = 0.05;      ///< Hz per mm/s
    double rotationMinCutoff = 3.0;     ///< Hz at rest
    double rotationBeta = 0.15;         ///< Hz per deg/s
    double derivativeCutoff = 1.0;      ///< Hz, smoothing of the speed estimate
};

/// Filters a stream of poses sampled at (possibly irregular) timestamps.
class PoseFilter {
public:
    explicit PoseFilter(const PoseFilterOptions& options = {}) : opt_(options) {}
    /// Adds the raw pose at time t (seconds, increasing) and returns the filtered pose.
    /// A non-increasing timestamp is treated as 1/30 s after the previous one.
    Pose filter(const Pose& raw, double t);
    /// Forgets the history: the next pose passes through unchanged.
    void reset() { initialized_ = false; }
    const PoseFilterOptions& options() const { return opt_; }

private:
    PoseFilterOptions opt_;
    bool initialized_ = false;
    double lastT_ = 0;
    Eigen::Vector3d t_ = Eigen::Vector3d::Zero(), dt_ = Eigen::Vector3d::Zero();  // filtered value, speed (m/s)
    Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
    double w_ = 0;  // filtered angular speed (rad/s)
    Eigen::Vector3d omega_ = Eigen::Vector3d::Zero();  // double exponential: rotation trend (rotation vector per s)
};

}  // namespace wrinkle
