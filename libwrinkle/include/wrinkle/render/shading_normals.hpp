/// \file render/shading_normals.hpp
/// The per-pixel shading normals that render() gives a height map (RenderOptions::heightMap),
/// as a buffer: for re-shading a wrinkled surface with another shading model (e.g.
/// facelab/photo_look.hpp) without a dense displaced mesh.
#pragma once

#include <opencv2/core.hpp>

#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle {

/// CV_32FC3 unit camera-space normals of `view`'s size: where `view` (a render of `mesh` by
/// `camera`, its triangleId and barycentric buffers) covers a pixel, the interpolated vertex
/// normal facing the camera tilted by `heightMapMm` (CV_32F mm over the UV square, as
/// RenderOptions::heightMap) exactly as render() shades it; 0 elsewhere. `metresPerUnit` as in
/// RenderOptions. Throws InvalidInputError when the mesh has no UVs, the height map is not
/// CV_32F or the buffers do not belong to the mesh.
cv::Mat heightShadingNormals(const FaceMesh& mesh, const Camera& camera, const RenderResult& view,
                             const cv::Mat& heightMapMm, double metresPerUnit = 0.0);

}  // namespace wrinkle
