/// \file rig.hpp
/// A blendshape rig: neutral N and named expression shapes sharing its topology.
/// Reconstruction follows the paper's Eq. 3: E = N + sum_i alpha_i * B_i with
/// B_i = expression_i - N (deltas).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle {
/// A blendshape rig (paper Eq. 3): neutral mesh N, expression deltas B_i, landmark and rigid vertices.
struct Rig {
    FaceMesh neutral;                          ///< N, with UVs when available; units in neutral.units
    std::vector<std::string> names;            ///< expression names (e.g. ARKit names)
    std::vector<Eigen::MatrixX3d> deltas;      ///< B_i = expression_i - N, each #V x 3
    std::vector<int> landmarkVertices;         ///< 68 iBUG/Multi-PIE landmark vertex indices (may be empty)
    std::vector<int> rigidVertices;            ///< vertices that move rigidly with the skull (may be empty)

    int numShapes() const { return static_cast<int>(deltas.size()); }
    int numVertices() const { return neutral.numVertices(); }

    /// E = N + sum_i weights[i] * B_i (weights.size() == numShapes()).
    Eigen::MatrixX3d reconstruct(const Eigen::VectorXd& weights) const;
    /// The full expression mesh i (neutral topology, positions N + B_i).
    FaceMesh expression(int i) const;
    /// Index of `name`, or -1.
    int find(const std::string& name) const;

    /// Throws InvalidInputError when shapes disagree in vertex count, have NaN,
    /// or indices are out of range.
    void validate(const std::string& what = "rig") const;
};

}  // namespace wrinkle
