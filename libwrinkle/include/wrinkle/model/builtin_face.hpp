/// \file model/builtin_face.hpp
/// A built-in procedural face rig, so demos and tests run on a fresh clone
/// without ../shared/data. It is a plausible, not pretty, head-front surface (a
/// mask from ear to ear and from the top of the forehead to under the chin) on a
/// regular (azimuth, elevation) grid with UVs, 68 iBUG/Multi-PIE landmark vertices
/// and procedural expression deltas that really deform the surface (jaw rotation
/// about a hinge, smile, brows, cheek blow, lips, ...).
///
/// Frame: x to the subject's left (viewer's right), y up, z out of the face
/// (toward a viewer in front); origin at the head centre, about 95 mm behind the
/// nose tip. The whole mesh is face region (default 241 x 201 = 48,441 vertices).
#pragma once

#include <string>
#include <vector>

#include "wrinkle/rig.hpp"

namespace wrinkle {
/// Options of builtinFace(): units, grid resolution and a few identity parameters.
struct FaceLabOptions {
    std::string units = "mm";   ///< "mm" (positions in millimetres) or "m" (metres)
    int columns = 241;          ///< grid vertices across (azimuth -100..100 degrees); >= 21
    int rows = 201;             ///< grid vertices down (elevation -62..72 degrees); >= 21
    double headWidthMm = 150.0; ///< ear-to-ear width at cheek level
    double noseLengthMm = 1.0;  ///< scale of the nose protrusion (1 = default)
    bool allExpressions = true; ///< false: only neutral (no deltas), for geometry-only tests
};

/// The expression names of builtinFace(), in rig order (the paper's list, section 4):
/// smile, grin, browLower, browRaiser, mouthOpen, jawLeft, jawRight, jawForward,
/// mouthLeft, mouthRight, cheekBlow, lipFunnel, lipPucker, chinRaiser, eyeBlinkLeft, eyeBlinkRight.
const std::vector<std::string>& builtinExpressionNames();

/// Builds the rig. neutral has UVs (u = azimuth, v = elevation, row-major grid)
/// and normals; landmarkVertices has 68 entries in iBUG order; rigidVertices are
/// the forehead top and the sides that no expression moves.
/// Throws InvalidInputError on bad units or grid size.
Rig builtinFace(const FaceLabOptions& options = {});

/// The built-in face's neutral alone (no expression deltas), mm, on a 121x101 grid
/// (about 12k vertices): the face for a photo without a mesh of its own
/// with an analytic surface (`wrinkle-synth run --mesh procedural`; `--mesh builtin` is
/// the ICT mean face); landmarkVertices as in builtinFace().
Rig builtinNeutralFace();

/// The grid vertex index of (column, row) in builtinFace()'s mesh.
inline int builtinGridIndex(const FaceLabOptions& options, int column, int row) {
    return row * options.columns + column;
}

}  // namespace wrinkle
