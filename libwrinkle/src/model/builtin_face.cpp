// The built-in procedural face: a cylindrical-grid head front with Gaussian
// facial features and procedural expression deltas (see builtin_face.hpp).
#include "wrinkle/model/builtin_face.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTopY = 105.0, kBottomY = -118.0;    // mm, grid rows span this height
constexpr double kAzimuthDeg = 100.0;                // grid columns span +-this

double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}
double gauss(double X, double Y, double cx, double cy, double sx, double sy) {
    const double dx = (X - cx) / sx, dy = (Y - cy) / sy;
    return std::exp(-0.5 * (dx * dx + dy * dy));
}
/// Gaussian mirrored on both sides (x = +-cx).
double gauss2(double X, double Y, double cx, double cy, double sx, double sy) {
    return gauss(X, Y, cx, cy, sx, sy) + gauss(X, Y, -cx, cy, sx, sy);
}

/// Catmull-Rom through values at y = 105, 80, ..., -120 (25 mm apart).
double profile(const std::array<double, 10>& v, double y) {
    const double s = std::clamp((105.0 - y) / 25.0, 0.0, 8.999);
    const int i = static_cast<int>(s);
    const double t = s - i;
    const double p0 = v[std::max(0, i - 1)], p1 = v[i], p2 = v[i + 1], p3 = v[std::min(9, i + 2)];
    return 0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
}
const std::array<double, 10> kHalfWidth{58, 68, 72, 73, 74, 72, 66, 55, 40, 27};   // a(y), mm
const std::array<double, 10> kFrontDepth{62, 81, 88, 89, 90, 90, 88, 86, 80, 58};  // c(y), mm

/// Facial features as a z offset (mm) at base position (X, Y).
double features(double X, double Y, double nose) {
    double d = 0;
    // Nose: ridge from the bridge (Y 32) to the tip (Y -3), tip bulb, wings.
    const double tr = std::clamp((32.0 - Y) / 36.0, 0.0, 1.0);
    const double ridgeW = smoothstep(-14, -4, Y) * (1 - smoothstep(30, 42, Y));
    const double sx = 5.0 + 3.0 * tr;
    d += nose * (4.0 + 8.0 * tr) * ridgeW * std::exp(-0.5 * X * X / (sx * sx));
    d += nose * 9.0 * gauss(X, Y, 0, -3, 8, 6.5);
    d += nose * 5.0 * gauss2(X, Y, 13, -11, 5.5, 4.5);
    // Eye sockets with closed, convex lids.
    d += -10.0 * gauss2(X, Y, 32, 30, 15, 11) + 4.0 * gauss2(X, Y, 32, 30, 10, 6);
    // Brow ridge, glabella, cheekbones.
    d += 5.0 * gauss2(X, Y, 30, 47, 20, 6) + 3.0 * gauss(X, Y, 0, 42, 10, 8);
    d += 6.0 * gauss2(X, Y, 44, 8, 16, 12);
    // Lips, the line between them, philtrum, chin, mentolabial fold.
    d += 4.0 * gauss(X, Y, 0, -42, 20, 4) + 4.5 * gauss(X, Y, 0, -52, 18, 4.5);
    d += -3.0 * gauss(X, Y, 0, -47, 24, 1.6) - 1.0 * gauss(X, Y, 0, -31, 3, 6);
    d += 7.0 * gauss(X, Y, 0, -84, 18, 11) - 2.0 * gauss(X, Y, 0, -64, 16, 4);
    d += 3.0 * gauss2(X, Y, 30, -30, 12, 14);
    return d;
}

struct Base {
    double X, Y, az;  // base position (before features) and azimuth (radians)
};

/// Jaw region weight: 1 below the lips, fading up toward the ears.
double jawWeight(double X, double Y) {
    const double side = smoothstep(25, 60, std::abs(X));
    const double thr = -47.0 + 35.0 * side;
    const double halfWidth = 3.0 + 12.0 * side;
    return 1.0 - smoothstep(thr - halfWidth, thr + halfWidth, Y);
}

using Delta = Eigen::Vector3d;

/// One procedural expression's displacement (mm) at a vertex.
Delta expressionDelta(int k, const Base& b, const Eigen::Vector3d& p) {
    const double X = b.X, Y = b.Y;
    const double sgnX = X >= 0 ? 1.0 : -1.0;
    const double corner = gauss2(X, Y, 24, -47, 12, 10);
    const double cheek = gauss2(X, Y, 38, -15, 16, 14);
    const double lips = gauss(X, Y, 0, -47, 20, 10);
    const double wj = jawWeight(X, Y);
    Delta d = Delta::Zero();
    switch (k) {
        case 0:  // smile
            d += corner * Delta(sgnX * 5, 7, -3) + cheek * Delta(sgnX * 1, 4, 3);
            d += gauss(X, Y, 0, -42, 20, 5) * Delta(0, 1.5, 0);
            break;
        case 1:  // grin: wide smile with parted lips
            d += corner * Delta(sgnX * 8, 6, -4) + cheek * Delta(sgnX * 1.5, 5, 4);
            d += gauss(X, Y, 0, -42, 22, 4) * Delta(0, 3, 0) + gauss(X, Y, 0, -53, 22, 5) * Delta(0, -4, 0);
            break;
        case 2:  // browLower: brows down and together (frown)
            d += gauss2(X, Y, 28, 46, 20, 10) * Delta(-sgnX * 2.5, -5, 1) + gauss(X, Y, 0, 40, 10, 10) * Delta(0, -3, -2);
            break;
        case 3: {  // browRaiser: forehead up
            const double wf = smoothstep(15, 40, Y) * (1 - smoothstep(70, 92, Y)) * gauss(X, 0, 0, 0, 50, 1);
            d += wf * Delta(0, 6, 0) + gauss2(X, Y, 32, 35, 11, 5) * Delta(0, 2, 0);
            break;
        }
        case 4: {  // mouthOpen: jaw rotation about the hinge + forward glide; lips part into a cavity
            const double theta = 13.0 * kPi / 180.0 * wj;
            const Eigen::Vector3d h(0, -8, 0);
            const Eigen::Vector3d q = p - h;
            const Eigen::Vector3d r(q.x(), q.y() * std::cos(theta) - q.z() * std::sin(theta),
                                    q.y() * std::sin(theta) + q.z() * std::cos(theta));
            d += r - q + wj * Delta(0, -2, 4);
            d += 4.0 * wj * (1 - wj) * gauss(X, 0, 0, 0, 18, 1) * Delta(0, 0, -18);
            break;
        }
        case 5:  // jawLeft (subject's left = +x)
            d += wj * Delta(7, 0, 0);
            break;
        case 6:  // jawRight
            d += wj * Delta(-7, 0, 0);
            break;
        case 7:  // jawForward
            d += wj * Delta(0, -1, 6);
            break;
        case 8:  // mouthLeft
            d += gauss(X, Y, 0, -47, 22, 12) * Delta(7, 0, -1);
            break;
        case 9:  // mouthRight
            d += gauss(X, Y, 0, -47, 22, 12) * Delta(-7, 0, -1);
            break;
        case 10:  // cheekBlow: cheeks out along +-x and forward, lips pressed forward
            d += gauss(X, Y, 38, -35, 16, 16) * Delta(6, 0, 7) + gauss(X, Y, -38, -35, 16, 16) * Delta(-6, 0, 7);
            d += lips * Delta(0, 0, 2);
            break;
        case 11:  // lipFunnel: lips forward and rounded, slightly open
            d += lips * Delta(-X * 0.25, 0, 7) + gauss(X, Y, 0, -42, 18, 4) * Delta(0, 2, 0) +
                 gauss(X, Y, 0, -52, 18, 4) * Delta(0, -2, 0);
            break;
        case 12:  // lipPucker: lips forward, corners in, pressed together
            d += lips * Delta(-X * 0.45, 0, 9) + gauss(X, Y, 0, -42, 18, 4) * Delta(0, -1, 0) +
                 gauss(X, Y, 0, -52, 18, 4) * Delta(0, 1, 0);
            break;
        case 13:  // chinRaiser: chin up and forward, lower lip pushed up
            d += gauss(X, Y, 0, -80, 22, 14) * Delta(0, 5, 3) + gauss(X, Y, 0, -53, 20, 6) * Delta(0, 3, 2);
            break;
        case 14:  // eyeBlinkLeft (+x eye): upper lid down over the eye
            d += gauss(X, Y, 32, 34, 11, 5) * Delta(0, -4, 1);
            break;
        case 15:  // eyeBlinkRight
            d += gauss(X, Y, -32, 34, 11, 5) * Delta(0, -4, 1);
            break;
        default:
            break;
    }
    return d;
}

/// 0 on the rigid skull part (forehead top, sides above the jaw), 1 on the mobile face.
double mobility(const Base& b) {
    const double azDeg = std::abs(b.az) * 180.0 / kPi;
    return (1 - smoothstep(75, 90, b.Y)) * (1 - smoothstep(65, 80, azDeg) * smoothstep(-10, 8, b.Y));
}

/// iBUG 68 landmark targets in base (X, Y) coordinates, mm.
std::vector<Eigen::Vector2d> landmarkTargets() {
    std::vector<Eigen::Vector2d> t;
    for (int k = 0; k <= 16; ++k) {  // jaw contour, subject's right (-x) to left
        const double s = std::abs(k - 8) / 8.0;
        const double Y = 20.0 - 117.0 * std::pow(1.0 - s, 1.15);
        const double X = (k < 8 ? -1.0 : 1.0) * 0.95 * profile(kHalfWidth, Y) * std::pow(std::sin(s * kPi / 2), 0.6);
        t.emplace_back(k == 8 ? 0.0 : X, Y);
    }
    const double brow[5][2] = {{55, 44}, {46, 49}, {36, 51}, {25, 50}, {13, 47}};  // outer -> inner
    for (int k = 0; k < 5; ++k) t.emplace_back(-brow[k][0], brow[k][1]);      // 17..21
    for (int k = 4; k >= 0; --k) t.emplace_back(brow[k][0], brow[k][1]);      // 22..26
    for (double y : {33.0, 23.0, 12.0, -3.0}) t.emplace_back(0.0, y);         // 27..30
    const double nostril[5][2] = {{-12, -13}, {-6, -15}, {0, -16}, {6, -15}, {12, -13}};
    for (auto& n : nostril) t.emplace_back(n[0], n[1]);                       // 31..35
    const double eye[6][2] = {{45, 30}, {37, 34}, {27, 34}, {18, 30}, {27, 26}, {37, 26}};  // right eye, outer first
    for (auto& e : eye) t.emplace_back(-e[0], e[1]);                          // 36..41
    const double eyeL[6][2] = {{18, 30}, {27, 34}, {37, 34}, {45, 30}, {37, 26}, {27, 26}};
    for (auto& e : eyeL) t.emplace_back(e[0], e[1]);                          // 42..47
    const double outer[12][2] = {{-24, -47}, {-16, -42}, {-7, -39}, {0, -40}, {7, -39}, {16, -42},
                                 {24, -47},  {16, -54},  {7, -57},  {0, -58}, {-7, -57}, {-16, -54}};
    for (auto& m : outer) t.emplace_back(m[0], m[1]);                         // 48..59
    const double inner[8][2] = {{-20, -47}, {-8, -45.5}, {0, -45.5}, {8, -45.5}, {20, -47}, {8, -48.5}, {0, -48.5}, {-8, -48.5}};
    for (auto& m : inner) t.emplace_back(m[0], m[1]);                         // 60..67
    return t;
}

}  // namespace

const std::vector<std::string>& builtinExpressionNames() {
    static const std::vector<std::string> names{
        "smile",     "grin",       "browLower", "browRaiser", "mouthOpen", "jawLeft",
        "jawRight",  "jawForward", "mouthLeft", "mouthRight", "cheekBlow", "lipFunnel",
        "lipPucker", "chinRaiser", "eyeBlinkLeft", "eyeBlinkRight"};
    return names;
}

Rig builtinFace(const FaceLabOptions& o) {
    if (o.units != "mm" && o.units != "m")
        throw InvalidInputError("builtinFace: units must be \"mm\" or \"m\", not '" + o.units + "'");
    if (o.columns < 21 || o.rows < 21 || o.columns > 4001 || o.rows > 4001)
        throw InvalidInputError("builtinFace: columns and rows must be 21..4001");
    if (!(o.headWidthMm > 40 && o.headWidthMm < 400) || !(o.noseLengthMm >= 0 && o.noseLengthMm < 5))
        throw InvalidInputError("builtinFace: headWidthMm must be 40..400 and noseLengthMm 0..5");
    const int C = o.columns, R = o.rows, nv = C * R;
    const double widthScale = o.headWidthMm / 150.0;
    const double unit = o.units == "m" ? 1e-3 : 1.0;

    Rig rig;
    FaceMesh& m = rig.neutral;
    m.units = o.units;
    m.vertices.resize(nv, 3);
    m.uvs.resize(nv, 2);
    std::vector<Base> base(nv);
    Eigen::MatrixX3d posMm(nv, 3);
    for (int r = 0; r < R; ++r) {
        const double tv = static_cast<double>(r) / (R - 1);
        const double Y = kTopY + (kBottomY - kTopY) * tv;
        const double a = profile(kHalfWidth, Y) * widthScale, c = profile(kFrontDepth, Y);
        for (int col = 0; col < C; ++col) {
            const double tu = static_cast<double>(col) / (C - 1);
            const double az = (-kAzimuthDeg + 2 * kAzimuthDeg * tu) * kPi / 180.0;
            const double X = a * std::sin(az);
            const int i = r * C + col;
            const double fade = smoothstep(0.2, 0.6, std::cos(az));
            const double z = c * std::cos(az) + fade * features(X / widthScale, Y, o.noseLengthMm);
            posMm.row(i) << X, Y, z;
            base[i] = Base{X / widthScale, Y, az};
            m.uvs.row(i) << tu, 1.0 - tv;
        }
    }
    m.triangles.resize(2 * (C - 1) * (R - 1), 3);
    int f = 0;
    for (int r = 0; r + 1 < R; ++r)
        for (int col = 0; col + 1 < C; ++col) {
            const int p00 = r * C + col, p10 = p00 + 1, p01 = p00 + C, p11 = p01 + 1;
            m.triangles.row(f++) << p00, p01, p11;  // counter-clockwise seen from the front (+z)
            m.triangles.row(f++) << p00, p11, p10;
        }
    m.uvTriangles = m.triangles;
    m.vertices = posMm * unit;
    updateNormals(m);

    if (o.allExpressions) {
        const auto& names = builtinExpressionNames();
        for (int k = 0; k < static_cast<int>(names.size()); ++k) {
            Eigen::MatrixX3d d(nv, 3);
            for (int i = 0; i < nv; ++i) {
                const double mob = mobility(base[i]);
                const Eigen::Vector3d di =
                    mob > 0 ? Eigen::Vector3d(mob * unit * expressionDelta(k, base[i], posMm.row(i).transpose()))
                            : Eigen::Vector3d::Zero();
                d.row(i) = di.transpose();
            }
            rig.names.push_back(names[k]);
            rig.deltas.push_back(std::move(d));
        }
    }
    // Landmarks: nearest front-half vertex to each target in the front projection.
    for (const Eigen::Vector2d& t : landmarkTargets()) {
        int best = -1;
        double bestD = std::numeric_limits<double>::max();
        for (int i = 0; i < nv; ++i) {
            if (std::abs(base[i].az) > 88.0 * kPi / 180.0) continue;
            const double dx = posMm(i, 0) - t.x() * widthScale, dy = posMm(i, 1) - t.y();
            const double dd = dx * dx + dy * dy;
            if (dd < bestD) {
                bestD = dd;
                best = i;
            }
        }
        rig.landmarkVertices.push_back(best);
    }
    for (int i = 0; i < nv; ++i)
        if (mobility(base[i]) == 0.0) rig.rigidVertices.push_back(i);
    rig.validate("builtinFace");
    return rig;
}

Rig builtinNeutralFace() {
    FaceLabOptions o;
    o.allExpressions = false;
    o.columns = 121;
    o.rows = 101;
    return builtinFace(o);
}

}  // namespace wrinkle
