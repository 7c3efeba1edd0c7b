/// \file facelab/capture_scene.hpp
/// Synthetic RGB-D captures with exact ground truth: a rig with weights and a
/// head pose seen by a 640x480 Kinect-like camera at 0.5-1.0 m (render + noise).
/// The head frame is the rig's own frame converted to metres (x to the subject's
/// left, y up, z out of the face); headPose maps it to the camera:
/// x_camera = headPose * (metresPerUnit * x_rig).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/render/kinect_noise.hpp"
#include "wrinkle/render/renderer.hpp"
#include "wrinkle/rig.hpp"

namespace wrinkle {
/// How renderCapture() renders a frame: camera, shading, optional ground-truth wrinkles, noise.
struct CaptureOptions {
    Intrinsics intrinsics = Intrinsics::kinect();
    RenderOptions render;            ///< lights, albedo, heightMap (wrinkles as per-pixel shading)
    /// Optional ground-truth wrinkles: when set, each frame shades
    /// composeWrinkleHeight(*wrinkles, wrinkleActivation(rig names, weights,
    /// wrinkleRestAmplitude)), i.e. wrinkles deepen with the expressions that cause them
    /// (overrides render.heightMap).
    std::shared_ptr<const WrinkleField> wrinkles;
    double wrinkleRestAmplitude = 0.25;
    bool depthNoise = true;          ///< apply KinectNoiseOptions to the depth
    KinectNoiseOptions noise;
    bool rgbNoise = true;            ///< apply RgbNoiseOptions to the colour image
    RgbNoiseOptions rgb;
};

/// One frame and its ground truth.
struct CaptureFrame {
    cv::Mat rgb;                     ///< CV_8UC3 BGR (noisy when rgbNoise)
    cv::Mat depth;                   ///< CV_32F metres, 0 = invalid (noisy when depthNoise)
    RenderResult clean;              ///< noise-free buffers: depth, normals, triangleId, barycentric, mask
    Eigen::VectorXd weights;         ///< the rig weights used
    Pose headPose;                   ///< head (metres) -> camera
    Intrinsics intrinsics;
    Eigen::MatrixX3d cameraVertices; ///< posed mesh vertices in camera space, metres
    std::vector<Eigen::Vector2d> landmarks;  ///< projected landmark vertices, pixels (empty if the rig has none)
    std::vector<bool> landmarkVisible;       ///< landmark in front of the depth buffer (not occluded)
};

/// The head pose that puts the rig's bounding-box centre at `distanceM` on the
/// optical axis, face toward the camera, then turns it by yaw (about the head's
/// y), pitch (x) and roll (z), degrees. Positive yaw turns the face to the subject's left.
Pose frontalHeadPose(const Rig& rig, double distanceM, double yawDeg = 0.0, double pitchDeg = 0.0,
                     double rollDeg = 0.0);

/// Renders the frame E = N + sum w_i B_i posed by headPose. The rig's units must be
/// known ("mm", "cm", "m"). Throws InvalidInputError on a weights size mismatch.
CaptureFrame renderCapture(const Rig& rig, const Eigen::VectorXd& weights, const Pose& headPose,
                           const CaptureOptions& options = {}, std::uint64_t seed = 1);

}  // namespace wrinkle
