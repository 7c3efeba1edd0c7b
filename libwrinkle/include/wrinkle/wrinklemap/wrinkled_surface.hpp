/// \file wrinklemap/wrinkled_surface.hpp
/// The tracked wrinkled surface of one frame (paper 4 + Eq. 3): the rig mesh
/// E(t) = N + sum_i alpha_i(t) B_i, refined where the frame's wrinkle displacement
/// D(t) (wrinklemap/wrinkle_blend.hpp) is non-zero, and displaced along its
/// normals by D(t) sampled at each vertex's UV. For offline renders and OBJ export;
/// a viewer shades D(t) per pixel instead (render/renderer.hpp heightMap does the
/// same on the CPU without refinement).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

/// Options of wrinkledSurface().
struct WrinkledSurfaceOptions {
    double maxEdgeMm = 0.5;         ///< refine faces under the wrinkles until their longest edge is at most this
    int maxIterations = 4;          ///< at most this many 1-to-4 rounds
    double minDisplacementMm = 1e-3;///< texels with |D| below this count as no wrinkle
    long long maxVertices = 3'000'000;  ///< refinement stops before exceeding this
};

/// `mesh` supplies topology, UVs and units (the rig neutral); `vertices` the posed
/// positions (#V x 3, e.g. Rig::reconstruct(weights)); `displacementMm` the frame's
/// CV_32F map over the UV square (uv_raster.hpp convention). Returns the refined,
/// displaced mesh (its first #V vertices are the rig's, displaced; UVs kept;
/// normals updated). Throws InvalidInputError on a mesh without UVs, unknown
/// units, a vertex count mismatch or a non-float map.
FaceMesh wrinkledSurface(const FaceMesh& mesh, const Eigen::MatrixX3d& vertices, const cv::Mat& displacementMm,
                         const WrinkledSurfaceOptions& options = {});

}  // namespace wrinkle
