// Face-lab ground truth for rig construction (issue 8): a "person" made from a
// template (ICT identity modes, or a differently shaped built-in face), its scan
// sets (5 head poses per expression, Kinect noise) and per-expression scoring.
#pragma once

#include <Eigen/Dense>
#include <cstdio>
#include <string>
#include <vector>

#include "wrinkle/geometry/rigid_align.hpp"
#include "wrinkle/blendshape/rig_builder.hpp"
#include "wrinkle/blendshape/rig_evaluation.hpp"
#include "wrinkle/blendshape/rig_template.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/ict_rig.hpp"

namespace wrinkle::test {

/// The true person and the template it is rebuilt from.
struct RigCase {
    Rig truth;              ///< true neutral + true expressions (names = capture names)
    RigTemplate templ;      ///< what buildRig starts from
    std::vector<int> evalVertices;  ///< face area without eyes and mouth interior
};

/// Built-in face: the template is the default face; the person is wider with a longer nose.
inline RigCase builtinCase(int columns, int rows, const std::vector<std::string>& names) {
    FaceLabOptions t;
    t.columns = columns;
    t.rows = rows;
    FaceLabOptions p = t;
    p.headWidthMm = 158.0;
    p.noseLengthMm = 1.15;
    RigCase c;
    c.templ.name = "builtin";
    c.templ.rig = builtinFace(t);
    const Rig person = builtinFace(p);
    c.truth = rigForExpressions(person, names);
    c.evalVertices = faceEvaluationVertices(c.truth);
    return c;
}

/// ICT-FaceKit: the person is the ICT neutral plus a fixed mix of its 10 identity modes.
inline RigCase ictCase(const std::string& ictDir, const std::vector<std::string>& names) {
    RigCase c;
    c.templ = loadRigTemplate(ictDir);
    Eigen::VectorXd coeffs(10);
    coeffs << 1.2, -0.9, 0.7, 0.6, -0.6, 0.5, -0.4, 0.4, 0.3, -0.3;
    const Rig person = mixIdentity(c.templ.rig, ictDir, coeffs.head(c.templ.identityModes.size()));
    c.truth = rigForExpressions(person, names);
    c.evalVertices = faceEvaluationVertices(c.truth, c.templ.fitVertices);
    return c;
}

/// Writes the capture folders: neutral + every truth expression.
inline void writeCaptures(const RigCase& c, const std::string& dir, const ScanSetOptions& scan = {},
                          std::uint64_t seed = 7) {
    std::vector<std::string> all{"neutral"};
    all.insert(all.end(), c.truth.names.begin(), c.truth.names.end());
    writeScanSet(dir, c.truth, all, scan, CaptureOptions{}, seed);
}

/// Per-shape errors of a built rig against the truth (neutral first), in mm.
struct ShapeScore {
    std::string name;
    VertexErrorStats error;
};
/// With `align`, one rigid transform (Kabsch of the built neutral onto the true one
/// over the evaluation vertices) is applied to every built shape first: it removes
/// the frame ambiguity (where the head's origin is), not per-expression errors.
inline std::vector<ShapeScore> scoreRig(const RigCase& c, const Rig& built, bool align = true) {
    const double mm = millimetresPerUnit(c.truth.neutral.units);
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::RowVector3d t = Eigen::RowVector3d::Zero();
    if (align) {
        Eigen::MatrixX3d A(c.evalVertices.size(), 3), B(c.evalVertices.size(), 3);
        for (size_t i = 0; i < c.evalVertices.size(); ++i) {
            A.row(i) = built.neutral.vertices.row(c.evalVertices[i]);
            B.row(i) = c.truth.neutral.vertices.row(c.evalVertices[i]);
        }
        const Eigen::Isometry3d T = rigidAlign(A, B);
        R = T.linear();
        t = T.translation().transpose();
    }
    auto place = [&](const Eigen::MatrixX3d& X) -> Eigen::MatrixX3d { return (X * R.transpose()).rowwise() + t; };
    std::vector<ShapeScore> out;
    out.push_back({"neutral", vertexError(place(built.neutral.vertices), c.truth.neutral.vertices, c.evalVertices, mm)});
    for (int i = 0; i < built.numShapes(); ++i) {
        const int k = c.truth.find(built.names[i]);
        if (k < 0) continue;
        const Eigen::MatrixX3d b = place(built.neutral.vertices + built.deltas[i]);
        const Eigen::MatrixX3d t = c.truth.neutral.vertices + c.truth.deltas[k];
        out.push_back({built.names[i], vertexError(b, t, c.evalVertices, mm)});
    }
    return out;
}

}  // namespace wrinkle::test
