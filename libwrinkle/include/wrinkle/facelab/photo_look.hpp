/// \file facelab/photo_look.hpp
/// A harder colour image of a face-lab frame: a re-shading of renderCapture()'s clean
/// buffers (depth, normals) that breaks the assumptions of a Lambertian, one-albedo,
/// distant-light model (what the face fit's shading term assumes), written independently of
/// the fit: spatially varying albedo (smooth blotches fixed to the skin, darker brows and a
/// beard region with stubble, redder lips, eyes), a white key light with Blinn-Phong
/// specular highlights (stronger on the forehead and nose), a second coloured fill light,
/// a soft cast-shadow band, camera exposure and gamma, a textured grey background,
/// eyeballs in the eye openings and sensor noise (read + shot). Regions come from the frame's true landmark
/// projections.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include "wrinkle/facelab/capture_scene.hpp"

namespace wrinkle {

/// How renderPhotoLook() shades. Colours are linear RGB in [0, 1]; directions point from
/// the surface toward the light in the camera frame (x right, y down, z away from the camera).
struct PhotoLookOptions {
    Eigen::Vector3d skin{0.72, 0.50, 0.40};        ///< base skin albedo (RGB, linear)
    double blotches = 0.30;                         ///< relative albedo variation of the smooth blotches
    int blotchCount = 60;                           ///< blotches on the head (radius 6-25 mm)
    double browDarkening = 0.6;                     ///< brows: albedo *= 1 - browDarkening
    double beardDarkening = 0.45;                   ///< chin, cheeks below the nose, upper lip
    double stubble = 0.25;                          ///< per-pixel relative albedo noise in the beard
    double lipRedness = 0.35;                       ///< lips: green and blue *= 1 - lipRedness
    Eigen::Vector3d keyDirection{-0.45, -0.45, -0.77};  ///< key light: upper left, in front
    Eigen::Vector3d keyColor{1.0, 0.97, 0.92};
    Eigen::Vector3d fillDirection{0.8, 0.1, -0.6};      ///< fill light: from the right
    Eigen::Vector3d fillColor{0.12, 0.20, 0.38};        ///< bluish
    Eigen::Vector3d ambient{0.06, 0.06, 0.07};
    double specular = 0.10;                         ///< Blinn-Phong ks everywhere on the skin
    double specularOily = 0.45;                     ///< added ks on the forehead and nose
    double shininess = 40.0;
    double shadow = 0.55;                           ///< soft shadow band: key light *= 1 - shadow at its darkest
    double exposure = 1.15;                         ///< multiplies linear radiance before the gamma
    double gamma = 2.2;                             ///< out = (exposure * radiance)^(1/gamma)
    double background = 0.35;                       ///< grey level of the background (linear)
    double backgroundTexture = 0.35;                ///< relative smooth texture of the background
    double readNoise = 2.5;                         ///< Gaussian sigma, 8-bit levels
    double shotNoise = 0.6;                         ///< sigma = shotNoise * sqrt(level), 8-bit levels
    /// Fill the render's holes (pixels without a surface that the background does not reach:
    /// the mesh's eye openings, a parted mouth) as a photo shows them: an eyeball behind the lids
    /// (sclera, iris, pupil, a corneal glint, lit like the skin) within an eye width of an eye's
    /// centre, dark elsewhere. false: the background shows through them (the renders before).
    bool fillHoles = true;
};

/// The frame re-shaded as above: CV_8UC3 BGR of frame.clean's size. Needs frame.clean
/// (depth, normals) and frame.landmarks (68, the ibug order; without them no regions are
/// drawn). Deterministic for a seed. Throws InvalidInputError when the clean buffers are
/// missing or of another type.
cv::Mat renderPhotoLook(const CaptureFrame& frame, const PhotoLookOptions& options = {}, std::uint64_t seed = 1);

}  // namespace wrinkle
