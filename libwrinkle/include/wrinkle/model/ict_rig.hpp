/// \file model/ict_rig.hpp
/// The ICT-FaceKit face area (../shared/data/ict-facekit: neutral, 57 ARKit-named
/// expressions, 10 identity modes, centimetres, MIT licence) as a Rig, and new
/// identities made by mixing its identity modes.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "wrinkle/model/face_model.hpp"
#include "wrinkle/rig.hpp"

namespace wrinkle {
/// Options of loadIctRig().
struct IctRigOptions {
    /// Expression names to load (file stem, e.g. "mouthSmile_L"); empty = every
    /// *.obj in the folder except the neutral and identity*.obj, sorted by name.
    std::vector<std::string> expressions;
    /// Expression names left out of the default list (e.g. PupilDilate_L/R, which move
    /// nothing in the face area).
    std::vector<std::string> exclude;
};

/// Reads `dir`/generic_neutral_mesh.obj (units "cm"), the expressions as deltas
/// (expression - neutral), landmarkVertices (68, iBUG order) and rigidVertices
/// (those of idx_to_rigid_verts inside the face area) from vertex_indices.json.
/// Throws IoError (missing/unreadable file) or InvalidInputError (vertex counts
/// differ, bad JSON), naming the file.
Rig loadIctRig(const std::string& dir, const IctRigOptions& options = {});

/// The identity shape vectors mode_k - neutral (cm) of identity000.obj.. in `dir`
/// (as many as exist, at most `maxModes`).
std::vector<Eigen::MatrixX3d> loadIctIdentityModes(const std::string& dir, int maxModes = 10);

/// The folder as a morphable FaceModel: loadIctRig(dir, options) plus every identity
/// mode (identity000.obj..), named by file stem. Throws as loadIctRig.
FaceModel loadIctFaceModel(const std::string& dir, const IctRigOptions& options = {});

/// A new person: neutral' = N + sum_k coefficients[k] * (mode_k - N); expression
/// deltas are kept (transferred unchanged, a first-order approximation).
/// coefficients.size() must not exceed the number of modes (InvalidInputError).
Rig mixIdentity(const Rig& rig, const std::string& dir, const Eigen::VectorXd& coefficients);

}  // namespace wrinkle
