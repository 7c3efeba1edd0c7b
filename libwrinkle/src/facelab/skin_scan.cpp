// A skin patch as a wrinkled scan mesh + texture (see skin_scan.hpp).
#include "wrinkle/facelab/skin_scan.hpp"

#include <cmath>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/uv_raster.hpp"

namespace wrinkle {

SkinScan makeSkinScan(const SkinPatch& patch, const SkinScanOptions& options) {
    if (patch.heightMm.empty() || patch.heightMm.type() != CV_32F || patch.photo.size() != patch.heightMm.size())
        throw InvalidInputError("makeSkinScan: the patch has no height / photo");
    const int W = patch.heightMm.cols, H = patch.heightMm.rows;
    const double p = patch.mmPerPixel, r = options.bendRadiusMm;
    FaceMesh m;
    m.units = "mm";
    m.vertices.resize(W * H, 3);
    m.uvs.resize(W * H, 2);
    Eigen::MatrixX3d normals(W * H, 3);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int v = y * W + x;
            const double sx = (x - 0.5 * (W - 1)) * p, sy = -(y - 0.5 * (H - 1)) * p;  // mm, y up
            if (r > 0) {
                const double a = sx / r;
                m.vertices.row(v) << r * std::sin(a), sy, r * (std::cos(a) - 1.0);
                normals.row(v) << std::sin(a), 0.0, std::cos(a);
            } else {
                m.vertices.row(v) << sx, sy, 0.0;
                normals.row(v) << 0.0, 0.0, 1.0;
            }
            m.uvs.row(v) = texelToUv(x, y, W, H).transpose();
        }
    m.triangles.resize(2 * (W - 1) * (H - 1), 3);
    int t = 0;
    for (int y = 0; y + 1 < H; ++y)
        for (int x = 0; x + 1 < W; ++x) {
            const int a = y * W + x, b = a + 1, c = a + W, d = c + 1;  // c is below a (image y down, mesh y up)
            m.triangles.row(t++) << a, c, d;
            m.triangles.row(t++) << a, d, b;
        }
    m.uvTriangles = m.triangles;
    SkinScan s;
    s.smooth = m;
    updateNormals(s.smooth);
    s.detail = m;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            s.detail.vertices.row(y * W + x) += double(patch.heightMm.at<float>(y, x)) * normals.row(y * W + x);
    updateNormals(s.detail);
    s.texture = patch.photo.clone();
    s.heightMm = patch.heightMm.clone();
    s.mmPerPixel = p;
    return s;
}

}  // namespace wrinkle
