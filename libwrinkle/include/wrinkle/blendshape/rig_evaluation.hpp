/// \file blendshape/rig_evaluation.hpp
/// Ground-truth scoring of a built rig (issue 8 "Must show"): per-vertex error of
/// each reconstructed shape against the true mesh in mm, over the face area
/// without the eyes and the mouth interior.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "wrinkle/rig.hpp"

namespace wrinkle {
/// Per-vertex distance statistics between two meshes of one topology, millimetres.
struct VertexErrorStats {
    double meanMm = 0, p95Mm = 0, maxMm = 0;
    int vertices = 0;
    std::string report() const;  ///< "mean 0.41 mm, 95th 0.93 mm, max 2.1 mm over 5210 vertices"
};

/// |a_i - b_i| over `vertices` (empty = all), converted with mmPerUnit.
/// Throws InvalidInputError when a and b differ in size or an index is out of range.
VertexErrorStats vertexError(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b, const std::vector<int>& vertices,
                             double mmPerUnit);

/// Face-area vertices of a rig in its own frame (x, y in the face plane): inside
/// the polygon of the jaw landmarks 0..16 and the brows 26..17 raised by
/// foreheadMm, and not within marginMm of the eye openings (36..41, 42..47) or
/// the inner lips (60..67) in the neutral. `candidates` (empty = all) restricts it
/// further (e.g. ICT's fitting vertices). Needs 68 landmarks (InvalidInputError).
std::vector<int> faceEvaluationVertices(const Rig& rig, const std::vector<int>& candidates = {},
                                        double foreheadMm = 25.0, double eyeMarginMm = 3.0,
                                        double mouthMarginMm = 2.0);

}  // namespace wrinkle
