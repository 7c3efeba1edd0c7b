/// \file render/renderer.hpp
/// Software z-buffer rasterizer (CPU, one thread, no window): shaded RGB, depth,
/// normals, triangle-id / barycentric buffers and a coverage mask of a triangle
/// mesh seen by a pinhole camera (wrinkle/camera.hpp conventions: x right, y down,
/// looking down +z, pixel centres at integers). Used for previews and for the
/// face lab's RGB-D frames with exact ground truth.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

/// A directional light given in camera space.
struct DirectionalLight {
    Eigen::Vector3d towardLight{-0.35, -0.45, -1.0};  ///< surface-to-light direction, camera space (normalized on use)
    double intensity = 0.7;                           ///< diffuse intensity (1 = full albedo at normal incidence)
};

/// Shading and unit options of render(). Defaults: one key light from the upper
/// left of the camera, a light skin tone, soft specular.
struct RenderOptions {
    /// Metres per mesh unit. 0 = take it from mesh.units ("mm" 0.001, "cm" 0.01,
    /// "m" 1); a mesh with units "unknown" then throws InvalidInputError.
    /// Vertices are world points: x_camera = camera.worldToCamera * (metresPerUnit * v).
    double metresPerUnit = 0.0;
    std::vector<DirectionalLight> lights{DirectionalLight{}};  ///< usually one or two
    double ambient = 0.3;                        ///< ambient term added to the diffuse sum
    cv::Vec3d albedo{0.55, 0.66, 0.86};          ///< constant skin colour, BGR in [0, 1]
    cv::Mat albedoTexture;                       ///< optional CV_8UC3 BGR texture over the mesh UVs (bilinear); overrides albedo
    Eigen::MatrixX3d vertexColors;               ///< optional #V x 3 BGR in [0, 1] (interpolated); overrides texture and albedo
    double specular = 0.06;                      ///< Blinn-Phong specular strength (0 = pure Lambert)
    double shininess = 20.0;                     ///< Blinn-Phong exponent
    /// Optional CV_32F height in mm over the UV square (column 0 = u 0, row 0 = v 1).
    /// Per-pixel shading normals follow the displaced surface P + h n (exact tangent
    /// frame from the triangle's UV Jacobian), so fine wrinkles shade without a dense mesh.
    cv::Mat heightMap;
    bool heightDisplacesDepth = true;            ///< also offset depth by h along the normal
    double exposure = 1.0;                       ///< multiplies the final colour
    cv::Vec3b background{0, 0, 0};               ///< BGR of uncovered pixels
    bool cullBackFaces = false;                  ///< false: two-sided (normals flipped to face the camera)
    double nearPlane = 0.01;                     ///< metres; triangles with a vertex nearer are skipped
    std::vector<std::uint8_t> maskTriangles;     ///< optional #F flags: only flagged triangles set `mask` (empty = all)
};

/// All buffers are intrinsics.height x intrinsics.width.
struct RenderResult {
    cv::Mat rgb;          ///< CV_8UC3 BGR shaded image
    cv::Mat depth;        ///< CV_32F camera z in metres, 0 = background
    cv::Mat normals;      ///< CV_32FC3 unit camera-space interpolated vertex normals (facing the camera), 0 = background
    cv::Mat triangleId;   ///< CV_32S triangle index, -1 = background
    cv::Mat barycentric;  ///< CV_32FC3 perspective-correct barycentrics (weights of the triangle's 3 vertices)
    cv::Mat mask;         ///< CV_8U 255 where a (mask-flagged) triangle is visible, else 0
    int coveredPixels = 0;
    double milliseconds = 0.0;  ///< wall time of the render

    /// Depth as CV_16U millimetres (rounded; 0 = background or beyond 65.535 m).
    cv::Mat depthMillimetres() const;
    /// One line: size, covered pixels, time.
    std::string report() const;
};

/// Renders `mesh` (needs UVs only when a texture or height map is given).
/// Throws InvalidInputError on an invalid mesh, bad sizes (texture, vertexColors,
/// maskTriangles) or unknown units with metresPerUnit == 0.
RenderResult render(const FaceMesh& mesh, const Camera& camera, const RenderOptions& options = {});

/// Same, with `vertices` (#V x 3, mesh units) replacing mesh.vertices (e.g. a rig's
/// reconstruction E = N + sum alpha_i B_i) without copying the topology.
RenderResult render(const FaceMesh& mesh, const Eigen::MatrixX3d& vertices, const Camera& camera,
                    const RenderOptions& options = {});

/// Metres per unit used by render(): options.metresPerUnit, or from mesh.units.
double resolveMetresPerUnit(const FaceMesh& mesh, double metresPerUnit);

}  // namespace wrinkle
