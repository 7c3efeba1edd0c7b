// Face-lab ground truth for rig construction (issue 8): a "person" made from a
// template (ICT identity modes, or a differently shaped built-in face), its scan
// sets (5 head poses per expression, Kinect noise) and per-expression scoring.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "wrinkle/geometry/rigid_align.hpp"
#include "wrinkle/blendshape/rig_builder.hpp"
#include "wrinkle/blendshape/rig_evaluation.hpp"
#include "wrinkle/blendshape/rig_template.hpp"
#include "wrinkle/blendshape/rig_wrinkles.hpp"
#include "wrinkle/displace/wrinkle_displacement.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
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

/// Per vertex: the UV of its first corner (NaN without one).
inline std::vector<Eigen::Vector2d> vertexUvs(const FaceMesh& m) {
    std::vector<Eigen::Vector2d> uv(m.numVertices(), Eigen::Vector2d(NAN, NAN));
    for (int f = 0; f < m.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(uv[m.triangles(f, k)].x())) uv[m.triangles(f, k)] = m.uvs.row(m.uvTriangles(f, k)).transpose();
    return uv;
}

/// Pearson correlation of two equally long samples.
inline double pearson(const std::vector<double>& x, const std::vector<double>& y) {
    const double n = double(x.size());
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        sx += x[i];
        sy += y[i];
        sxx += x[i] * x[i];
        syy += y[i] * y[i];
        sxy += x[i] * y[i];
    }
    const double vx = sxx / n - sx * sx / (n * n), vy = syy / n - sy * sy / (n * n);
    return (sxy / n - sx * sy / (n * n)) / std::sqrt(std::max(1e-30, vx * vy));
}

/// A wrinkled rig shape against the wrinkles its capture was rendered with.
struct WrinkleScore {
    std::string name;
    int inside = 0;                 ///< rig vertices in the wrinkle neighbourhood (displaced)
    double maxInsideMm = 0, maxOutsideMm = 0;  ///< largest |wrinkled - smooth| inside / outside it
    double correlation = 0;         ///< Pearson: offset along the normal vs true height, inside vertices
    int compared = 0;
    std::string report() const {
        char b[300];
        std::snprintf(b, sizeof b,
                      "%-12s %5d rig vertices in the wrinkle regions, max offset %.3f mm inside, %.4f mm outside; "
                      "correlation with the true height %.3f over %d vertices",
                      name.c_str(), inside, maxInsideMm, maxOutsideMm, correlation, compared);
        return b;
    }
};

/// Scores wrinkled shape `s` of `wr` (built rig `built`, its capture rendered with
/// `capture.wrinkles` at weight 1 of the truth's shape of that name). The built rig
/// must share the truth's UVs (same template grid / ICT topology).
inline WrinkleScore scoreWrinkledShape(const RigCase& c, const Rig& built, const RigWrinkleResult& wr, size_t s,
                                       const CaptureOptions& capture) {
    const WrinkledShape& ws = wr.shapes[s];
    WrinkleScore out;
    out.name = ws.name;
    const int k = built.find(ws.name), tk = c.truth.find(ws.name);
    if (k < 0 || tk < 0 || !capture.wrinkles) return out;
    const FaceMesh smooth = built.expression(k);
    const Eigen::MatrixX3d normals = computeVertexNormals(smooth.vertices, smooth.triangles);
    Eigen::VectorXd weights = Eigen::VectorXd::Zero(c.truth.numShapes());
    weights[tk] = 1.0;
    const cv::Mat H = captureWrinkleHeight(c.truth, weights, capture);
    const auto uv = vertexUvs(built.neutral);
    const double mm = millimetresPerUnit(built.neutral.units);
    const std::vector<bool>& hood = wr.rigNeighbourhood[s];
    std::vector<double> disp, truth;
    for (int v = 0; v < built.numVertices(); ++v) {
        const Eigen::RowVector3d d = ws.vertices.row(v) - smooth.vertices.row(v);
        if (!hood[v]) {
            out.maxOutsideMm = std::max(out.maxOutsideMm, d.norm() * mm);
            continue;
        }
        ++out.inside;
        out.maxInsideMm = std::max(out.maxInsideMm, d.norm() * mm);
        const Eigen::Vector2d t = uvToTexel(uv[v], H.cols, H.rows);
        const double h = sampleBilinear(H, t.x(), t.y());
        if (!std::isfinite(h)) continue;
        disp.push_back(d.dot(normals.row(v)) * mm);
        truth.push_back(h);
    }
    out.compared = static_cast<int>(disp.size());
    if (out.compared > 2) out.correlation = pearson(disp, truth);
    return out;
}

/// Capture options for wrinkle tests: the face lab's true wrinkles of `truth`
/// (deepening with the expressions), seen closer and sharper than a Kinect: 0.48 mm
/// per pixel on the face at 0.55 m (the wrinkle-synth round trip's pitch); at a
/// Kinect's 1.3 mm per pixel the 0.6-2 mm wide furrows are below the pixel pitch.
inline CaptureOptions wrinkledCaptureOptions(const Rig& truth, std::uint64_t seed = 3) {
    CaptureOptions co;
    WrinkleFieldOptions wo;
    wo.seed = seed;
    co.wrinkles = std::make_shared<const WrinkleField>(generateWrinkleField(truth.neutral, truth.landmarkVertices, wo));
    Intrinsics& in = co.intrinsics;
    in.width = 720;
    in.height = 900;
    in.fx = in.fy = 1150;
    in.cx = (in.width - 1) * 0.5;
    in.cy = (in.height - 1) * 0.5;
    return co;
}

}  // namespace wrinkle::test
