/// \file model/face_model.hpp
/// A morphable face model: a blendshape rig (neutral, expression deltas, 68 landmark
/// vertices) plus identity modes that make new people from the neutral. The
/// ICT-FaceKit face area is one (ict_rig.hpp loads it from its OBJ folder,
/// face_model_io.hpp from the repository's compact binary under data/).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "wrinkle/rig.hpp"

namespace wrinkle {

/// A rig with identity modes: person(c) = N + sum_k c_k I_k, expression deltas shared.
struct FaceModel {
    Rig rig;                                     ///< neutral N (units in rig.neutral.units), deltas, landmarks
    std::vector<Eigen::MatrixX3d> identityModes; ///< I_k = mode_k - N, #V x 3 each (same units)
    std::vector<std::string> identityNames;      ///< e.g. "identity000"
    std::string name;                            ///< where it came from (file or folder)
    /// Optional (68 or empty): where a photo landmark detector (dlib) puts the 68 points on
    /// this model, which differs from the model's own landmark vertices by a few mm (brows,
    /// nose, lips); calibrated on face-lab renders (facelab/landmark_calibration.hpp).
    /// fitFaceModel() matches photo landmarks to these when present.
    std::vector<int> detectorLandmarkVertices;

    int numVertices() const { return rig.numVertices(); }
    int numIdentityModes() const { return static_cast<int>(identityModes.size()); }
    /// N + sum_k identity[k] I_k + sum_i expression[i] B_i (sizes at most the counts;
    /// missing entries are 0). Throws InvalidInputError when a vector is too long.
    Eigen::MatrixX3d shape(const Eigen::VectorXd& identity, const Eigen::VectorXd& expression) const;
    /// The rig of person `identity` (neutral' = N + sum c_k I_k, deltas kept).
    Rig person(const Eigen::VectorXd& identity) const;
    /// Throws InvalidInputError (prefixed by `what`) on mismatched vertex counts or non-finite values.
    void validate(const std::string& what = "face model") const;
};

}  // namespace wrinkle
