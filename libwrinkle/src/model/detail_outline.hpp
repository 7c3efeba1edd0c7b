// The face's outline in a photo matched to the model's occluding contour (the fit's dense silhouette term).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/model/face_fit.hpp"
#include "wrinkle/model/face_model.hpp"

namespace wrinkle::detail {

/// One outline correspondence: a model vertex on the outer occluding contour, the image
/// edge point found along the contour's normal, and that normal (unit, image plane).
struct OutlineMatch {
    int vertex;
    Eigen::Vector2d edge, normal;
};

/// The photo's edges (smoothed grey-level gradient) and the model's outline vertices.
/// match() finds the model's outer silhouette in the current pose (front-facing vertices
/// with a back-facing neighbour whose outward side lies outside the projected mesh, mesh
/// borders excluded), and for each of them the strongest edge across it within a search
/// range (the gradient's component along the contour normal, a local maximum above a
/// threshold relative to the face's own edges); vertices with no such edge are left out.
class OutlineEdges {
public:
    /// `image`: the photo (CV_8UC3 BGR or CV_8UC1); `mesh`: the model's neutral (topology and,
    /// with `region`, which vertices may take part: empty = all); `smoothPx`: Gaussian sigma of
    /// the edge image; `faceBox`: where the face's own edge strength is measured (an edge
    /// counts when it is at least `threshold` x the 90th percentile of the gradient there; only
    /// the box and 0.75 of its size around it are searched). `colour`: with a BGR photo, the
    /// edge strength across a direction n is the colour gradient's, sqrt(sum over the channels
    /// of (grad_c . n)^2), so that skin against a background of the same grey still shows
    /// (false: the grey image's gradient).
    OutlineEdges(const cv::Mat& image, const FaceMesh& mesh, std::vector<bool> region, double smoothPx,
                 const cv::Rect& faceBox, double threshold = 0.5, bool colour = false);
    /// `cameraVertices`: the current shape in the camera frame (metres); `searchPx`: how far
    /// along the normal (each way) an edge is looked for.
    std::vector<OutlineMatch> match(const Eigen::MatrixX3d& cameraVertices, const Intrinsics& k, double searchPx) const;

private:
    std::vector<cv::Mat> gx_, gy_;  // CV_32F gradient of each smoothed channel (one: the grey image)
    /// The edge strength across unit direction n at crop pixel x (0 off the crop).
    double strength(const Eigen::Vector2d& x, const Eigen::Vector2d& n) const;
    Eigen::MatrixX3i triangles_;
    std::vector<std::vector<int>> neighbours_;
    std::vector<bool> usable_;  // in the region and not on a mesh border
    double minEdge_ = 0;
    Eigen::Vector2d origin_;  // the photo's crop (the face box and a margin) that gx_, gy_ cover
};

/// One-ring neighbours of each of `numVertices` vertices and whether each lies on the mesh's
/// border (an edge used by one triangle).
void vertexRings(const Eigen::MatrixX3i& triangles, int numVertices, std::vector<std::vector<int>>& neighbours,
                 std::vector<bool>& border);

/// Which vertices of `model` may match the photo's outline (per vertex; FaceFitOptions::outlineRegion).
std::vector<bool> outlineRegion(const FaceModel& model, OutlineRegion region);

}  // namespace wrinkle::detail
