/// \file blendshape/rig_template.hpp
/// The template a personalized rig is built from (paper section 4): a rig whose
/// neutral is fitted to the user's neutral scan and whose expression deltas seed
/// the user's expressions, plus its identity modes when it has any (ICT-FaceKit's
/// 10 PCA modes; the built-in face has none), and the paper's capture list.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "wrinkle/rig.hpp"

namespace wrinkle {
/// A template rig (paper 4) with its optional identity model and fitting vertices.
struct RigTemplate {
    std::string name;                              ///< "builtin", "ict" or the folder it came from
    Rig rig;                                       ///< template neutral + expression deltas (template units)
    std::vector<Eigen::MatrixX3d> identityModes;   ///< mode_k - neutral, #V x 3 each (may be empty)
    std::vector<int> fitVertices;                  ///< face-area vertices used for fitting (empty = all)
};

/// "builtin" (model/ procedural built-in face, mm), "ict" or "ict:DIR" ($WRINKLE_DATA_DIR/ict-facekit, else
/// ../shared/data/ict-facekit, else the repository's data/ict_face.wfm), a `.wfm` face
/// model file (model/face_model_io.hpp), a folder with the ICT-FaceKit layout (identity
/// modes and idx_to_fitting_verts are read when present), or a rig folder (rig_io.hpp).
/// Throws IoError / InvalidInputError naming what is missing or wrong.
RigTemplate loadRigTemplate(const std::string& spec);

/// A rig as the CLIs name it (`--rig`): "builtin" (the procedural built-in face), "ict" (as
/// loadRigTemplate resolves it, falling back to data/ict_face.wfm), "ict:DIR", a `.wfm` face
/// model, an ICT-FaceKit folder, a rig folder (manifest.json / rig.json) or a .gltf/.glb
/// file. Only the rig: no identity modes. Throws IoError naming the path when it is none of these.
Rig loadRigSpec(const std::string& spec);

/// One capture of the paper's list as a mix of template shapes (e.g. ICT "smile" =
/// mouthSmile_L + mouthSmile_R).
struct ExpressionRecipe {
    std::string name;
    std::vector<std::pair<std::string, double>> shapes;
};

/// The paper's capture list (section 4: neutral, smile, brow lower, brow raiser, jaw
/// left/right/forward, mouth left/right, mouth open, cheek blowing, lip funnel,
/// lip pucker, grin, chin raiser) plus eye blinks and four more for 20 expressions,
/// as ARKit-named (ICT) mixes. Names match builtinExpressionNames() where they overlap.
const std::vector<ExpressionRecipe>& paperExpressionRecipes();

/// The delta of capture `name` in `rig`: its own shape when the rig has one of that
/// name, else the recipe's mix when every shape of it exists. Returns false otherwise.
bool templateDelta(const Rig& rig, const std::string& name, Eigen::MatrixX3d& delta);

/// A rig whose shapes are `names` made by templateDelta (e.g. the ICT rig turned
/// into the paper's list). Throws InvalidInputError for a name it cannot make.
Rig rigForExpressions(const Rig& rig, const std::vector<std::string>& names);

}  // namespace wrinkle
