// Per-expression wrinkle maps: bake, texel pitch, tangent-space normals.
#include "wrinkle/wrinklemap/wrinkle_map.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "wrinklemap/detail_uv_triangle.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

double WrinkleMap::maxAbsMm() const {
    if (displacementMm.empty()) return 0.0;
    double lo = 0, hi = 0;
    cv::minMaxLoc(displacementMm, &lo, &hi);
    return std::max(std::abs(lo), std::abs(hi));
}

void WrinkleMap::validate(const std::string& what) const {
    const std::string w = what + (name.empty() ? "" : " '" + name + "'");
    if (displacementMm.empty() || displacementMm.type() != CV_32FC1)
        throw InvalidInputError(w + ": the displacement is missing or not 32-bit float");
    if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != displacementMm.size()))
        throw InvalidInputError(w + ": the region mask is not 8-bit or its size differs from the displacement's");
    if (!cv::checkRange(displacementMm)) throw InvalidInputError(w + ": the displacement has NaN or Inf");
}

MapPitch measureMapPitch(const FaceMesh& mesh, int side) {
    if (!mesh.hasUvs()) throw InvalidInputError("texel pitch: the mesh has no texture coordinates");
    if (side <= 0) throw InvalidInputError("texel pitch: the map side must be positive");
    const double mm = millimetresPerUnit(mesh.units);
    std::vector<std::pair<double, double>> pitchArea;  // (pitch, 3D area)
    pitchArea.reserve(mesh.numTriangles());
    for (int f = 0; f < mesh.numTriangles(); ++f) {
        const Eigen::Vector3d a = mesh.vertices.row(mesh.triangles(f, 0)), b = mesh.vertices.row(mesh.triangles(f, 1)),
                              c = mesh.vertices.row(mesh.triangles(f, 2));
        const double a3 = 0.5 * (b - a).cross(c - a).norm() * mm * mm;
        const Eigen::Vector2d p = mesh.uvs.row(mesh.uvTriangles(f, 0)), q = mesh.uvs.row(mesh.uvTriangles(f, 1)),
                              r = mesh.uvs.row(mesh.uvTriangles(f, 2));
        const double auv = 0.5 * std::abs((q - p).x() * (r - p).y() - (q - p).y() * (r - p).x()) * double(side) * side;
        if (a3 > 0 && auv > 1e-12) pitchArea.emplace_back(std::sqrt(a3 / auv), a3);
    }
    MapPitch t;
    if (pitchArea.empty()) return t;
    std::sort(pitchArea.begin(), pitchArea.end());
    const double total = std::accumulate(pitchArea.begin(), pitchArea.end(), 0.0,
                                         [](double s, const auto& x) { return s + x.second; });
    double acc = 0;
    for (const auto& [p, a] : pitchArea) {
        acc += a;
        if (t.medianMm == 0 && acc >= 0.5 * total) t.medianMm = p;
        if (acc >= 0.9 * total) {
            t.p90Mm = p;
            break;
        }
    }
    if (t.p90Mm == 0) t.p90Mm = pitchArea.back().first;
    return t;
}

int wrinkleMapSide(const FaceMesh& mesh, const WrinkleMapOptions& o) {
    if (!(o.maxPitchMm > 0) || o.minSide < 64 || o.maxSide < o.minSide || o.maxSide > 16384)
        throw InvalidInputError("wrinkle maps: bad size options (maxPitchMm > 0, 64 <= minSide <= maxSide <= 16384)");
    // The pitch scales as 1 / side: measure at one side and solve.
    const double at1024 = measureMapPitch(mesh, 1024).medianMm;
    // 5 % margin: expressions stretch the skin (a brow raise the forehead) beyond the neutral.
    int side = static_cast<int>(std::ceil(1.05 * 1024.0 * at1024 / o.maxPitchMm));
    side = (side + 63) / 64 * 64;
    return std::clamp(side, (o.minSide + 63) / 64 * 64, o.maxSide / 64 * 64);
}

WrinkleMap bakeWrinkleMap(const DisplaceResult& d, const std::vector<cv::Rect>& regionBoxes, int side,
                          const WrinkleMapOptions& o) {
    const FaceMesh& m = d.mesh;
    if (!m.hasUvs()) throw InvalidInputError("wrinkle map: the wrinkled mesh has no texture coordinates");
    const int nv = m.numVertices();
    if (d.displacementMm.size() != nv || static_cast<int>(d.pixel.size()) != nv)
        throw InvalidInputError("wrinkle map: the wrinkle-stage result has no per-vertex displacement");
    if (side < 1 || side > 16384) throw InvalidInputError("wrinkle map: side must be in 1..16384");
    // Region membership per vertex: its height-image position inside a region box (grown).
    std::vector<cv::Rect> boxes;
    const int grow = 6 + std::max(0, o.maskGrowPx);
    for (const cv::Rect& r : regionBoxes) boxes.emplace_back(r.x - grow, r.y - grow, r.width + 2 * grow, r.height + 2 * grow);
    std::vector<float> inRegion(nv, 0.f);
    for (int v = 0; v < nv; ++v) {
        const Eigen::Vector2d& p = d.pixel[v];
        if (!std::isfinite(p.x()) || !std::isfinite(p.y())) continue;
        for (const auto& b : boxes)
            if (p.x() >= b.x && p.y() >= b.y && p.x() <= b.x + b.width && p.y() <= b.y + b.height) {
                inRegion[v] = 1.f;
                break;
            }
    }
    WrinkleMap map;
    map.displacementMm = cv::Mat::zeros(side, side, CV_32F);
    cv::Mat maskF = cv::Mat::zeros(side, side, CV_32F), state = cv::Mat::zeros(side, side, CV_8U);
    for (int f = 0; f < m.numTriangles(); ++f) {
        const int i0 = m.triangles(f, 0), i1 = m.triangles(f, 1), i2 = m.triangles(f, 2);
        const double d0 = d.displacementMm[i0], d1 = d.displacementMm[i1], d2 = d.displacementMm[i2];
        const float m0 = inRegion[i0], m1 = inRegion[i1], m2 = inRegion[i2];
        if (d0 == 0 && d1 == 0 && d2 == 0 && m0 == 0 && m1 == 0 && m2 == 0) continue;
        detail::forEachTexelInUvTriangle(m.uvs.row(m.uvTriangles(f, 0)).transpose(), m.uvs.row(m.uvTriangles(f, 1)).transpose(),
                                         m.uvs.row(m.uvTriangles(f, 2)).transpose(), side, side, 0.5,
                                         [&](int x, int y, double l0, double l1, double l2, bool strict) {
                                             uchar& st = state.at<uchar>(y, x);  // 0 none, 1 near, 2 inside
                                             if (st == 2 || (!strict && st == 1)) return;
                                             st = strict ? 2 : 1;
                                             map.displacementMm.at<float>(y, x) =
                                                 static_cast<float>(l0 * d0 + l1 * d1 + l2 * d2);
                                             maskF.at<float>(y, x) = static_cast<float>(l0 * m0 + l1 * m1 + l2 * m2);
                                         });
    }
    maskF.convertTo(map.mask, CV_8U, 255.0);
    map.mmPerTexel = measureMapPitch(m, side).medianMm;
    return map;
}

cv::Mat tangentNormalMap(const cv::Mat& D, const FaceMesh& mesh) {
    if (D.empty() || D.type() != CV_32FC1) throw InvalidInputError("normal map: the displacement is not 32-bit float");
    if (!mesh.hasUvs()) throw InvalidInputError("normal map: the mesh has no texture coordinates");
    const double mm = millimetresPerUnit(mesh.units);
    const int W = D.cols, H = D.rows;
    const ushort flat = 32768;  // (0 + 1) / 2 * 65535, rounded
    cv::Mat out(H, W, CV_16UC3, cv::Scalar(65535, flat, flat));  // BGR: z = 1, y = 0, x = 0
    auto at = [&](int x, int y) { return D.at<float>(std::clamp(y, 0, H - 1), std::clamp(x, 0, W - 1)); };
    for (int f = 0; f < mesh.numTriangles(); ++f) {
        const Eigen::Vector3d a = mesh.vertices.row(mesh.triangles(f, 0)), b = mesh.vertices.row(mesh.triangles(f, 1)),
                              c = mesh.vertices.row(mesh.triangles(f, 2));
        const Eigen::Vector2d p = mesh.uvs.row(mesh.uvTriangles(f, 0)), q = mesh.uvs.row(mesh.uvTriangles(f, 1)),
                              r = mesh.uvs.row(mesh.uvTriangles(f, 2));
        Eigen::Matrix2d duv;
        duv << (q - p).x(), (r - p).x(), (q - p).y(), (r - p).y();
        if (!(std::abs(duv.determinant()) > 1e-14)) continue;
        Eigen::Matrix<double, 3, 2> dp;
        dp.col(0) = (b - a) * mm;
        dp.col(1) = (c - a) * mm;
        const Eigen::Matrix<double, 3, 2> J = dp * duv.inverse();  // columns dP/du, dP/dv (mm per uv unit)
        const double pitchU = J.col(0).norm() / W, pitchV = J.col(1).norm() / H;  // mm per texel
        if (!(pitchU > 0 && pitchV > 0)) continue;
        detail::forEachTexelInUvTriangle(p, q, r, W, H, 0.5, [&](int x, int y, double, double, double, bool) {
            const float c0 = at(x, y), l = at(x - 1, y), rr = at(x + 1, y), up = at(x, y - 1), dn = at(x, y + 1);
            if (c0 == 0 && l == 0 && rr == 0 && up == 0 && dn == 0) return;
            const double sx = 0.5 * (rr - l) / pitchU;   // dD/du along +u, mm per mm
            const double sy = 0.5 * (up - dn) / pitchV;  // +v is up, rows go down
            const Eigen::Vector3d n = Eigen::Vector3d(-sx, -sy, 1.0).normalized();
            auto enc = [](double v) { return static_cast<ushort>(std::lround(std::clamp((v + 1.0) * 0.5, 0.0, 1.0) * 65535.0)); };
            out.at<cv::Vec<ushort, 3>>(y, x) = cv::Vec<ushort, 3>(enc(n.z()), enc(n.y()), enc(n.x()));
        });
    }
    return out;
}

}  // namespace wrinkle
