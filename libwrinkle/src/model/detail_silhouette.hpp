// Jaw-contour landmarks matched to a face mesh's silhouette (the fit's contour step).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"

namespace wrinkle::detail {

/// For each of the 16 jaw landmarks beside the chin (0-7, 9-16), a band of candidate
/// vertices across the jaw line through its default vertex (within half a band
/// width of the plane normal to the jaw curve there, on the same side of the face,
/// within a radius). match() picks, per landmark, the candidate on the current
/// occluding contour (front-facing with a back-facing neighbour, or on the mesh
/// border) whose projection is nearest to the image landmark, unless the default vertex
/// projects nearer still (a jaw point seen from the front lies on no occluding contour;
/// the nearest one is then under the chin or at the mesh border, centimetres away).
class JawSilhouette {
public:
    /// `mesh`: the model's neutral (its units); `landmarks`: its 68 landmark vertices.
    JawSilhouette(const FaceMesh& mesh, const std::vector<int>& landmarks, double bandMm = 8.0,
                  double radiusMm = 45.0);
    /// `cameraVertices`: the current shape in the camera frame (metres); returns the 68
    /// vertices to use (inner ones and landmarks without a contour candidate unchanged).
    std::vector<int> match(const Eigen::MatrixX3d& cameraVertices, const Intrinsics& k,
                           const std::vector<cv::Point2f>& points, const std::vector<int>& defaults) const;

private:
    Eigen::MatrixX3i triangles_;
    std::vector<std::vector<int>> neighbours_;
    std::vector<bool> border_;
    std::vector<std::vector<int>> candidates_;  // per landmark 0..16 (empty for the chin)
};

}  // namespace wrinkle::detail
