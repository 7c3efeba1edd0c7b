// Per-row weights of the tracker's point-to-plane rows from a depth sensor noise model
// (TrackerOptions::fitNoiseWeighting; used by weight_fit.cpp).
//
// Kinect v1 (Nguyen, Izadi, Lovell 2012): the axial spread at depth z (m) and incidence
// angle theta (between the surface normal and the view ray) is
//   sigma_z = 1.2 mm + 1.9 mm (z - 0.4)^2 + 0.1 mm / sqrt(z) * theta^2 / (pi/2 - theta)^2,
// and disparity quantization adds a step of 2.9 mm * z^2 (uniform: step^2 / 12).
// The noise moves a depth point along its view ray, so a point-to-plane residual sees
// it times cos(theta): the row's sigma is sigma_z * cos(theta) (mode 2) or sigma_z
// alone (mode 1, the axial spread as published).
#pragma once

#include <algorithm>
#include <cmath>

namespace wrinkle::track_detail {

/// Sigma (mm) of a point-to-plane residual at depth z (m) with cos(incidence) `cosTheta`,
/// `mode` 1 = axial spread, 2 = axial spread projected on the normal (x cos theta).
/// theta is clamped to 80 deg (the sensor drops most pixels past it).
inline float depthRowSigmaMm(float z, float cosTheta, int mode) {
    const float c = std::clamp(cosTheta, 0.17364818f, 1.0f);  // cos 80 deg
    const float th = std::acos(c);
    const float g = th / (1.5707963f - th);
    const float dz = z - 0.4f;
    const float axial = 1.2f + 1.9f * dz * dz + 0.1f / std::sqrt(std::max(z, 0.1f)) * g * g;
    const float step = 2.9f * z * z;
    const float total = std::sqrt(axial * axial + step * step / 12.f);
    return mode == 2 ? total * c : total;
}

}  // namespace wrinkle::track_detail
