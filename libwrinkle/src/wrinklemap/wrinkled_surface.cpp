// The tracked wrinkled surface of a frame: posed rig, refined under D(t), displaced.
#include "wrinkle/wrinklemap/wrinkled_surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "wrinkle/displace/wrinkle_displacement.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/subdivision.hpp"
#include "wrinkle/geometry/uv_raster.hpp"

namespace wrinkle {

FaceMesh wrinkledSurface(const FaceMesh& mesh, const Eigen::MatrixX3d& vertices, const cv::Mat& D,
                         const WrinkledSurfaceOptions& o) {
    if (!mesh.hasUvs()) throw InvalidInputError("wrinkledSurface: the mesh has no texture coordinates");
    if (vertices.rows() != mesh.numVertices())
        throw InvalidInputError("wrinkledSurface: " + std::to_string(vertices.rows()) + " posed vertices, the mesh " +
                                std::to_string(mesh.numVertices()));
    if (D.empty() || D.type() != CV_32FC1) throw InvalidInputError("wrinkledSurface: the displacement map is not 32-bit float");
    if (!(o.maxEdgeMm > 0) || o.maxIterations < 0) throw InvalidInputError("wrinkledSurface: bad options");
    const double mm = millimetresPerUnit(mesh.units);
    FaceMesh cur = mesh;
    cur.vertices = vertices;
    cur.normals.resize(0, 3);
    // Integral image of "wrinkle texel": a face covers wrinkles when its UV box holds one.
    cv::Mat on = cv::abs(D) >= o.minDisplacementMm, sum;
    cv::integral(on / 255, sum, CV_32S);
    const int W = D.cols, H = D.rows;
    auto covers = [&](const FaceMesh& m, int f) {
        double x0 = 1e30, x1 = -1e30, y0 = 1e30, y1 = -1e30;
        for (int k = 0; k < 3; ++k) {
            const Eigen::Vector2d t = uvToTexel(m.uvs.row(m.uvTriangles(f, k)).transpose(), W, H);
            x0 = std::min(x0, t.x()), x1 = std::max(x1, t.x()), y0 = std::min(y0, t.y()), y1 = std::max(y1, t.y());
        }
        const int a = std::clamp(static_cast<int>(std::floor(x0)) - 1, 0, W), b = std::clamp(static_cast<int>(std::ceil(x1)) + 2, 0, W);
        const int c = std::clamp(static_cast<int>(std::floor(y0)) - 1, 0, H), d = std::clamp(static_cast<int>(std::ceil(y1)) + 2, 0, H);
        if (a >= b || c >= d) return false;
        return sum.at<int>(d, b) - sum.at<int>(c, b) - sum.at<int>(d, a) + sum.at<int>(c, a) > 0;
    };
    for (int it = 0; it < o.maxIterations; ++it) {
        std::vector<bool> mask(cur.numTriangles(), false);
        int n = 0;
        for (int f = 0; f < cur.numTriangles(); ++f) {
            double longest = 0;
            for (int k = 0; k < 3; ++k)
                longest = std::max(longest, (cur.vertices.row(cur.triangles(f, k)) - cur.vertices.row(cur.triangles(f, (k + 1) % 3))).norm());
            if (longest * mm > o.maxEdgeMm && covers(cur, f)) mask[f] = true, ++n;
        }
        if (n == 0 || cur.numVertices() + 3LL * n > o.maxVertices) break;
        SubdivisionOptions so;
        so.iterations = 1;
        cur = subdivide(cur, so, mask).mesh;
    }
    // Displace along the normals by D at each vertex's (first) UV corner.
    const Eigen::MatrixX3d N = computeVertexNormals(cur.vertices, cur.triangles);
    std::vector<int> uvOf(cur.numVertices(), -1);
    for (int f = 0; f < cur.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k)
            if (uvOf[cur.triangles(f, k)] < 0) uvOf[cur.triangles(f, k)] = cur.uvTriangles(f, k);
    for (int v = 0; v < cur.numVertices(); ++v) {
        if (uvOf[v] < 0) continue;
        const Eigen::Vector2d t = uvToTexel(cur.uvs.row(uvOf[v]).transpose(), W, H);
        const double h = sampleBilinear(D, std::clamp(t.x(), 0.0, W - 1.0), std::clamp(t.y(), 0.0, H - 1.0));
        if (std::isfinite(h) && h != 0) cur.vertices.row(v) += (h / mm) * N.row(v);
    }
    updateNormals(cur);
    return cur;
}

}  // namespace wrinkle
