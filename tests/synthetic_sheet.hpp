// A curved skin sheet with exact ground truth for the exemplar and registration
// tests: a smooth neutral S0, an "expression" S1 (smooth bump + stretch + rigid
// motion of S0), known furrows h(u, v) in mm, and the detail mesh
// M_e = S1 + h * n(S1). Units: mm. UVs: (x / 60, y / 40).
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>

#include "wrinkle/face_mesh.hpp"
#include "wrinkle/geometry/uv_raster.hpp"

namespace wrinkle::test {

struct SyntheticSheet {
    FaceMesh neutral, expression, detail;
    double sizeX = 60, sizeY = 40;  // mm
    double depthRange = 0;          // max h - min h over the domain, mm

    // Furrow height (mm, <= 0) at UV (u, v): four horizontal, slightly wavy lines of
    // different depth, FWHM 1.6 mm, tapered towards their ends.
    static double height(double u, double v) {
        const double x = u * 60, y = v * 40;
        const double centres[4] = {12, 18, 24, 30};
        const double depths[4] = {0.25, 0.6, 0.4, 0.3};
        const double sigma = 1.6 / 2.355;
        double h = 0;
        for (int k = 0; k < 4; ++k) {
            const double yc = centres[k] + 0.8 * std::sin(x / 9.0 + k);
            const double taper = std::clamp((x - 8) / 6.0, 0.0, 1.0) * std::clamp((52 - x) / 6.0, 0.0, 1.0);
            const double d = y - yc;
            h -= depths[k] * taper * std::exp(-0.5 * d * d / (sigma * sigma));
        }
        return h;
    }
};

/// Builds the sheet with `step` mm vertex spacing.
inline SyntheticSheet makeSyntheticSheet(double step = 0.25) {
    SyntheticSheet s;
    const int nx = static_cast<int>(std::lround(s.sizeX / step)) + 1, ny = static_cast<int>(std::lround(s.sizeY / step)) + 1;
    FaceMesh m;
    m.units = "mm";
    m.vertices.resize(nx * ny, 3);
    m.uvs.resize(nx * ny, 2);
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const double x = s.sizeX * i / (nx - 1), y = s.sizeY * j / (ny - 1);
            m.vertices.row(j * nx + i) << x, y, -(x - 30) * (x - 30) / 160.0;  // cylinder-like bend
            m.uvs.row(j * nx + i) << x / s.sizeX, y / s.sizeY;
        }
    m.triangles.resize(2 * (nx - 1) * (ny - 1), 3);
    int t = 0;
    for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
            m.triangles.row(t++) << a, b, d;
            m.triangles.row(t++) << a, d, c;
        }
    m.uvTriangles = m.triangles;
    s.neutral = m;
    // Expression: a 3 mm bump, a lateral stretch, then a rigid motion (5 deg about y, shift).
    s.expression = m;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (int i = 0; i < m.numVertices(); ++i) {
        const double x = m.vertices(i, 0), y = m.vertices(i, 1);
        Eigen::Vector3d p = m.vertices.row(i).transpose();
        p.z() += 3.0 * std::exp(-((x - 22) * (x - 22) + (y - 24) * (y - 24)) / (2 * 12.0 * 12.0));
        p.x() += 1.5 * std::sin(M_PI * x / 60.0);
        s.expression.vertices.row(i) = (R * p + Eigen::Vector3d(2, -1, 3)).transpose();
    }
    const Eigen::MatrixX3d n = computeVertexNormals(s.expression.vertices, s.expression.triangles);
    s.detail = s.expression;
    double mn = 0, mx = -1e9;
    for (int i = 0; i < m.numVertices(); ++i) {
        const double h = SyntheticSheet::height(m.uvs(i, 0), m.uvs(i, 1));
        s.detail.vertices.row(i) += h * n.row(i);
        mn = std::min(mn, h);
        mx = std::max(mx, h);
    }
    s.depthRange = mx - mn;
    return s;
}

/// Ground-truth height image at the texel centres of a W x H UV grid.
inline cv::Mat syntheticTruth(int W, int H) {
    cv::Mat t(H, W, CV_32F);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const Eigen::Vector2d uv = texelToUv(x, y, W, H);
            t.at<float>(y, x) = static_cast<float>(SyntheticSheet::height(uv.x(), uv.y()));
        }
    return t;
}

/// An 8-bit texture whose luminance darkens in the furrows (T = 150 + 150 h).
inline cv::Mat syntheticTexture(int W, int H) {
    const cv::Mat t = syntheticTruth(W, H);
    cv::Mat g;
    t.convertTo(g, CV_8U, 150, 150);
    cv::Mat bgr;
    cv::merge(std::vector<cv::Mat>{g, g, g}, bgr);
    return bgr;
}

/// RMS of (a - b) and Pearson correlation over texels where mask != 0.
inline std::pair<double, double> rmseAndCorrelation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, se = 0;
    int n = 0;
    for (int y = 0; y < a.rows; ++y)
        for (int x = 0; x < a.cols; ++x)
            if (mask.at<uchar>(y, x)) {
                const double p = a.at<float>(y, x), q = b.at<float>(y, x);
                sa += p;
                sb += q;
                saa += p * p;
                sbb += q * q;
                sab += p * q;
                se += (p - q) * (p - q);
                ++n;
            }
    if (n == 0) return {0, 0};
    const double cov = sab / n - sa / n * sb / n, va = saa / n - sa / n * sa / n, vb = sbb / n - sb / n * sb / n;
    return {std::sqrt(se / n), cov / std::sqrt(std::max(1e-30, va * vb))};
}

}  // namespace wrinkle::test
