/// \file render/kinect_noise.hpp
/// A Kinect-v1-like depth noise model and RGB noise / exposure changes, for
/// rendered RGB-D frames whose clean answer is known. Seeded and reproducible
/// on every platform (own splitmix64 + Box-Muller generator, not std::*_distribution).
///
/// Depth model (Nguyen, Izadi, Lovell, "Modeling Kinect sensor noise for improved
/// 3D reconstruction and tracking", 3DIMPVT 2012):
///   axial  sigma_z(z, theta) = 1.2 mm + 1.9 mm * (z/1m - 0.4)^2
///                              + 0.1 mm / sqrt(z/1m) * theta^2 / (pi/2 - theta)^2
///   (about 1.3 mm at 0.6 m and 1.9 mm at 1 m for a surface facing the camera),
///   lateral sigma_L ~ 0.8 px (optional), disparity quantization: 1/z is rounded to
///   steps of 2.9 mm / 1 m^2, i.e. a depth step of 2.9 mm * (z/1m)^2.
/// The published sigma_z is the measured total spread, so the Gaussian part is
/// sqrt(sigma_z^2 - step^2/12) when quantization is on: the total matches the paper.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/camera.hpp"

namespace wrinkle {
/// Parameters of the Kinect-v1-like depth noise model of this file (mm, metres, px as named).
struct KinectNoiseOptions {
    double axialBaseMm = 1.2;          ///< sigma_z constant term, mm
    double axialQuadraticMm = 1.9;     ///< sigma_z coefficient of (z - axialOffsetM)^2, mm per m^2
    double axialOffsetM = 0.4;         ///< metres
    bool angleTerm = true;             ///< add Nguyen's grazing-angle term to sigma_z
    bool quantize = true;              ///< round disparity (1/z) to Kinect-like steps
    double quantStepMmAt1m = 2.9;      ///< depth step at 1 m, mm (step grows with z^2)
    double lateralSigmaPx = 0.0;       ///< > 0: each pixel reads the depth at a Gaussian-jittered neighbour (paper: ~0.8)
    double grazingAngleDeg = 78.0;     ///< pixels whose normal is more than this from the view ray are dropped
    int silhouetteBandPx = 1;          ///< pixels within this band of a background / depth edge may drop
    double silhouetteDropProb = 0.6;   ///< drop probability inside the band
    double depthEdgeM = 0.02;          ///< depth jump that counts as an edge, metres
    double randomDropProb = 0.0;       ///< extra independent dropout probability per pixel
    double minDepthM = 0.4;            ///< sensor range: nearer -> 0 (invalid)
    double maxDepthM = 4.0;            ///< sensor range: farther -> 0 (invalid)
};

/// Total axial sigma in metres at depth z (metres) and incidence angle theta (radians).
double kinectAxialSigma(double z, double theta, const KinectNoiseOptions& options = {});
/// Disparity quantization step in metres at depth z (metres).
double kinectQuantStep(double z, const KinectNoiseOptions& options = {});

/// Noisy copy of `depth` (CV_32F metres, 0 = invalid). `normals` (CV_32FC3 camera
/// space, same size) gives the incidence angle; pass an empty Mat to treat every
/// pixel as facing the camera (no angle term, no grazing dropout). Throws
/// InvalidInputError on wrong types or sizes.
cv::Mat applyKinectNoise(const cv::Mat& depth, const cv::Mat& normals, const Intrinsics& intrinsics,
                         const KinectNoiseOptions& options, std::uint64_t seed);

/// Photometric changes for robustness tests.
struct RgbNoiseOptions {
    double exposure = 1.0;      ///< multiplies intensities (0.5 = one stop under)
    double gamma = 1.0;         ///< out = 255 * (in/255)^(1/gamma) after exposure
    double sigma = 2.0;         ///< Gaussian read noise, 8-bit levels
    double shotNoise = 0.0;     ///< signal-dependent sigma = shotNoise * sqrt(level)
};

/// Noisy 8-bit copy of `rgb` (CV_8UC3); throws InvalidInputError on another type.
cv::Mat applyRgbNoise(const cv::Mat& rgb, const RgbNoiseOptions& options, std::uint64_t seed);

}  // namespace wrinkle
