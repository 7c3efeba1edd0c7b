/// \file render/preview.hpp
/// Preview images for people: a mesh shaded from the front and from a
/// three-quarter view, side by side, optionally coloured by a per-vertex value
/// (e.g. wrinkle height in mm). Every CLI's --preview writes one of these.
/// Meshes are assumed to be in the usual modelling frame (y up, the face looking
/// toward +z); `rotation` corrects other frames.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle {
/// Options of renderPreview() / writePreview().
struct PreviewOptions {
    int viewWidth = 480;                 ///< pixels per view
    int viewHeight = 560;                ///< pixels per view
    double threeQuarterYawDeg = 40.0;    ///< second view turned by this (0 = front view only)
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< applied to the mesh first (model frame fix)
    /// Optional #V per-vertex values (e.g. height in mm) shown as colour:
    /// blue (negative) - skin (0) - red (positive), saturating at +-valueRange.
    Eigen::VectorXd vertexValues;
    double valueRange = 0.0;             ///< 0 = max |value|
    cv::Mat heightMap;                   ///< optional CV_32F UV height (mm) for per-pixel shading (mesh needs UVs)
    bool colourByHeight = false;         ///< also colour by heightMap (same colour scale as vertexValues)
    cv::Mat albedoTexture;               ///< optional CV_8UC3 texture (mesh needs UVs)
    std::string title;                   ///< drawn in the top-left corner when not empty
};

/// The preview as CV_8UC3 BGR, (2 * viewWidth or viewWidth) x viewHeight. The
/// camera is fitted to the mesh's bounding box, so any units work.
/// Throws InvalidInputError on an invalid mesh or mismatched vertexValues.
cv::Mat renderPreview(const FaceMesh& mesh, const PreviewOptions& options = {});

/// renderPreview written as PNG (atomically). Throws IoError when it cannot be written.
void writePreview(const std::string& path, const FaceMesh& mesh, const PreviewOptions& options = {});

}  // namespace wrinkle
