// Jaw-contour landmarks matched to a face mesh's silhouette.
#include "model/detail_silhouette.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "model/detail_outline.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle::detail {

JawSilhouette::JawSilhouette(const FaceMesh& mesh, const std::vector<int>& lm, double bandMm, double radiusMm)
    : triangles_(mesh.triangles), candidates_(17) {
    if (lm.size() != 68) throw InvalidInputError("JawSilhouette: need 68 landmark vertices");
    const double mm = millimetresPerUnit(mesh.units);
    const int nv = mesh.numVertices();
    vertexRings(mesh.triangles, nv, neighbours_, border_);
    // the face's midline x: mean of the chin and the nose bridge
    const double midX = 0.5 * (mesh.vertices(lm[8], 0) + mesh.vertices(lm[27], 0));
    for (int i = 0; i < 17; ++i) {
        if (i == 8) continue;
        const Eigen::Vector3d p = mesh.vertices.row(lm[i]).transpose();
        const Eigen::Vector3d a = mesh.vertices.row(lm[std::max(0, i - 1)]).transpose();
        const Eigen::Vector3d b = mesh.vertices.row(lm[std::min(16, i + 1)]).transpose();
        Eigen::Vector3d d = b - a;
        if (!(d.norm() > 0)) continue;
        d.normalize();
        const double side = p.x() - midX;
        for (int v = 0; v < nv; ++v) {
            const Eigen::Vector3d q = mesh.vertices.row(v).transpose();
            if ((q.x() - midX) * side <= 0) continue;
            if (std::abs((q - p).dot(d)) * mm > 0.5 * bandMm) continue;
            if ((q - p).norm() * mm > radiusMm) continue;
            candidates_[i].push_back(v);
        }
    }
}

std::vector<int> JawSilhouette::match(const Eigen::MatrixX3d& V, const Intrinsics& k,
                                      const std::vector<cv::Point2f>& points, const std::vector<int>& defaults) const {
    std::vector<int> out = defaults;
    const Eigen::MatrixX3d N = computeVertexNormals(V, triangles_);
    const int nv = int(V.rows());
    // facing: n . (p - camera) < 0 (camera at the origin)
    std::vector<signed char> facing(nv);
    for (int v = 0; v < nv; ++v) facing[v] = N.row(v).dot(V.row(v)) < 0 ? 1 : 0;
    auto onContour = [&](int v) {
        if (!facing[v]) return false;
        if (border_[v]) return true;
        for (int u : neighbours_[v])
            if (!facing[u]) return true;
        return false;
    };
    for (int i = 0; i < 17; ++i) {
        if (candidates_[i].empty()) continue;
        auto distance = [&](int v) {
            if (!(V(v, 2) > 0)) return std::numeric_limits<double>::infinity();
            const double u = k.fx * V(v, 0) / V(v, 2) + k.cx, w = k.fy * V(v, 1) / V(v, 2) + k.cy;
            return std::hypot(u - points[i].x, w - points[i].y);
        };
        // the default vertex stays when it projects nearer than every contour candidate (a
        // jaw point seen from the front is on no occluding contour: the nearest one is then
        // under the chin or at the mesh's border, centimetres away)
        double best = distance(defaults[size_t(i)]);
        int bestV = -1;
        for (int v : candidates_[i]) {
            if (!onContour(v)) continue;
            const double d = distance(v);
            if (d < best) {
                best = d;
                bestV = v;
            }
        }
        if (bestV >= 0) out[i] = bestV;
    }
    return out;
}

}  // namespace wrinkle::detail
