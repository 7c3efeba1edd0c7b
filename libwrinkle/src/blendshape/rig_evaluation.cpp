// Ground-truth vertex errors of built rigs.
#include "wrinkle/blendshape/rig_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string VertexErrorStats::report() const {
    std::ostringstream s;
    s.precision(3);
    s << "mean " << meanMm << " mm, 95th " << p95Mm << " mm, max " << maxMm << " mm over " << vertices << " vertices";
    return s.str();
}

VertexErrorStats vertexError(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b, const std::vector<int>& vertices,
                             double mmPerUnit) {
    if (a.rows() != b.rows()) throw InvalidInputError("vertexError: meshes differ in vertex count");
    std::vector<double> e;
    auto add = [&](int i) {
        if (i < 0 || i >= a.rows()) throw InvalidInputError("vertexError: vertex index out of range");
        e.push_back(mmPerUnit * (a.row(i) - b.row(i)).norm());
    };
    if (vertices.empty())
        for (int i = 0; i < a.rows(); ++i) add(i);
    else
        for (int i : vertices) add(i);
    VertexErrorStats s;
    s.vertices = static_cast<int>(e.size());
    if (e.empty()) return s;
    double sum = 0;
    for (double x : e) sum += x;
    s.meanMm = sum / e.size();
    std::sort(e.begin(), e.end());
    s.p95Mm = e[std::min(e.size() - 1, static_cast<size_t>(std::ceil(0.95 * e.size())) - 1)];
    s.maxMm = e.back();
    return s;
}

namespace {

using P2 = Eigen::Vector2d;

bool inside(const std::vector<P2>& poly, const P2& p) {
    bool in = false;
    for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
        if ((poly[i].y() > p.y()) != (poly[j].y() > p.y()) &&
            p.x() < (poly[j].x() - poly[i].x()) * (p.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) + poly[i].x())
            in = !in;
    return in;
}

double edgeDistance(const std::vector<P2>& poly, const P2& p) {
    double d = 1e300;
    for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
        const P2 a = poly[j], b = poly[i], ab = b - a;
        const double t = std::clamp((p - a).dot(ab) / std::max(1e-300, ab.squaredNorm()), 0.0, 1.0);
        d = std::min(d, (a + t * ab - p).norm());
    }
    return d;
}

}  // namespace

std::vector<int> faceEvaluationVertices(const Rig& rig, const std::vector<int>& candidates, double foreheadMm,
                                        double eyeMarginMm, double mouthMarginMm) {
    if (rig.landmarkVertices.size() != 68)
        throw InvalidInputError("faceEvaluationVertices: the rig needs 68 landmark vertices");
    const double unit = millimetresPerUnit(rig.neutral.units);  // mm per unit
    const Eigen::MatrixX3d& V = rig.neutral.vertices;
    auto lm = [&](int k) { return P2(V(rig.landmarkVertices[k], 0), V(rig.landmarkVertices[k], 1)); };
    std::vector<P2> face, eyeL, eyeR, mouth;
    for (int k = 0; k <= 16; ++k) face.push_back(lm(k));
    for (int k = 26; k >= 17; --k) face.push_back(lm(k) + P2(0, foreheadMm / unit));
    for (int k = 36; k <= 41; ++k) eyeL.push_back(lm(k));
    for (int k = 42; k <= 47; ++k) eyeR.push_back(lm(k));
    for (int k = 60; k <= 67; ++k) mouth.push_back(lm(k));
    std::vector<int> cand = candidates;
    if (cand.empty())
        for (int i = 0; i < rig.numVertices(); ++i) cand.push_back(i);
    std::vector<int> out;
    for (int i : cand) {
        if (i < 0 || i >= rig.numVertices()) continue;
        const P2 p(V(i, 0), V(i, 1));
        if (!inside(face, p)) continue;
        auto near = [&](const std::vector<P2>& poly, double margin) {
            return inside(poly, p) || edgeDistance(poly, p) * unit < margin;
        };
        if (near(eyeL, eyeMarginMm) || near(eyeR, eyeMarginMm) || near(mouth, mouthMarginMm)) continue;
        out.push_back(i);
    }
    return out;
}

}  // namespace wrinkle
