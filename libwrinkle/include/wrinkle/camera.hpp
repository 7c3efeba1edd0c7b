/// \file camera.hpp
/// Pinhole camera model and rigid poses. Conventions: image x right, y down,
/// pixel centres at integer coordinates; the camera looks down +z; capture code
/// uses metres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

namespace wrinkle {

/// Pinhole intrinsics (no distortion) of a width x height image.
struct Intrinsics {
    double fx = 525.0, fy = 525.0;  ///< focal lengths in pixels
    double cx = 319.5, cy = 239.5;  ///< principal point in pixels
    int width = 640, height = 480;  ///< image size in pixels

    /// A Kinect-v1-like 640x480 camera (fx = fy = 525, centre 319.5, 239.5).
    static Intrinsics kinect() { return {}; }

    /// Camera-space point (z > 0) to pixel coordinates.
    Eigen::Vector2d project(const Eigen::Vector3d& p) const {
        return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
    }
    /// Pixel (u, v) at depth z to the camera-space point.
    Eigen::Vector3d unproject(double u, double v, double z) const {
        return {(u - cx) * z / fx, (v - cy) * z / fy, z};
    }
    /// Intrinsics of the same camera for an image resized by `scale`.
    Intrinsics scaled(double scale) const;
    bool operator==(const Intrinsics& o) const {
        return fx == o.fx && fy == o.fy && cx == o.cx && cy == o.cy && width == o.width && height == o.height;
    }
};

/// A rigid transform: x_camera = pose * x_world.
using Pose = Eigen::Isometry3d;

/// A camera = intrinsics + world-to-camera pose.
struct Camera {
    Intrinsics intrinsics;
    Pose worldToCamera = Pose::Identity();

    /// World point to pixel; returns false when it is behind the camera.
    bool projectWorld(const Eigen::Vector3d& world, Eigen::Vector2d& pixel, double* depth = nullptr) const;
};

/// JSON form: {"fx","fy","cx","cy","width","height"} and for Camera also
/// "rotation" (3x3 row-major, 9 numbers) and "translation" (3 numbers).
nlohmann::json toJson(const Intrinsics& k);
nlohmann::json toJson(const Camera& c);
/// Throws InvalidInputError naming `what` on missing or non-finite fields.
Intrinsics intrinsicsFromJson(const nlohmann::json& j, const std::string& what = "intrinsics");
Camera cameraFromJson(const nlohmann::json& j, const std::string& what = "camera");

}  // namespace wrinkle
