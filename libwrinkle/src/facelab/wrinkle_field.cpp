// Ground-truth wrinkle height fields in a mesh's UV space, placed from landmarks.
#include "wrinkle/facelab/wrinkle_field.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "facelab/detail_wrinkle_raster.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

std::string toString(WrinkleFamily f) {
    switch (f) {
        case WrinkleFamily::Forehead: return "forehead";
        case WrinkleFamily::CrowsFeet: return "crowsFeet";
        case WrinkleFamily::Frown: return "frown";
        case WrinkleFamily::Nasolabial: return "nasolabial";
        case WrinkleFamily::Patch: return "patch";
    }
    return "unknown";
}

std::string WrinkleField::report() const {
    char b[200];
    std::snprintf(b, sizeof b, "wrinkle field: %dx%d, %zu furrows in %zu regions, %.3f x %.3f mm/px", heightMm.cols,
                  heightMm.rows, wrinkles.size(), regions.size(), mmPerPixelU, mmPerPixelV);
    return b;
}

namespace {

/// The face's metric frame at an anchor: uv = uvAnchor + M * (X, Y) with X toward
/// the subject's left and Y up, in mm; fitted by least squares on nearby triangles.
struct LocalFrame {
    Eigen::Vector2d uv;
    Eigen::Matrix2d M;
};

class FaceFrames {
public:
    FaceFrames(const FaceMesh& mesh, const std::vector<int>& lm) : mesh_(mesh) {
        const double mmPerUnit = millimetresPerUnit(mesh.units);
        P_ = mesh.vertices * mmPerUnit;
        vertexUv_.assign(mesh.numVertices(), Eigen::Vector2d(-1, -1));
        for (int f = 0; f < mesh.numTriangles(); ++f)
            for (int c = 0; c < 3; ++c)
                if (vertexUv_[mesh.triangles(f, c)].x() < 0) vertexUv_[mesh.triangles(f, c)] = mesh.uvs.row(mesh.uvTriangles(f, c));
        lm_ = lm;
        ex_ = (P_.row(lm[45]) - P_.row(lm[36])).transpose();
        ey_ = (P_.row(lm[27]) - P_.row(lm[8])).transpose();
        if (ex_.norm() < 1e-6 || ey_.norm() < 1e-6) throw InvalidInputError("wrinkle field: degenerate landmarks");
        ex_.normalize();
        ey_ = (ey_ - ey_.dot(ex_) * ex_).normalized();
    }
    Eigen::Vector3d position(const std::vector<int>& ids) const {
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        for (int i : ids) p += P_.row(lm_[i]).transpose();
        return p / ids.size();
    }
    /// Local frame at the mean of the given landmarks.
    LocalFrame at(const std::vector<int>& ids, double radiusMm = 12.0) const {
        const Eigen::Vector3d a = position(ids);
        Eigen::Vector2d uv = Eigen::Vector2d::Zero();
        for (int i : ids) uv += vertexUv_[lm_[i]];
        uv /= ids.size();
        Eigen::Matrix2d DQ = Eigen::Matrix2d::Zero(), QQ = Eigen::Matrix2d::Zero();
        for (int f = 0; f < mesh_.numTriangles(); ++f) {
            const int i0 = mesh_.triangles(f, 0), i1 = mesh_.triangles(f, 1), i2 = mesh_.triangles(f, 2);
            const Eigen::Vector3d p0 = P_.row(i0), p1 = P_.row(i1), p2 = P_.row(i2);
            if (((p0 + p1 + p2) / 3 - a).norm() > radiusMm) continue;
            Eigen::Matrix2d Q, D;
            Q << (p1 - p0).dot(ex_), (p2 - p0).dot(ex_), (p1 - p0).dot(ey_), (p2 - p0).dot(ey_);
            const Eigen::Vector2d t0 = mesh_.uvs.row(mesh_.uvTriangles(f, 0)), t1 = mesh_.uvs.row(mesh_.uvTriangles(f, 1)),
                                  t2 = mesh_.uvs.row(mesh_.uvTriangles(f, 2));
            D.col(0) = t1 - t0;
            D.col(1) = t2 - t0;
            DQ += D * Q.transpose();
            QQ += Q * Q.transpose();
        }
        if (std::abs(QQ.determinant()) < 1e-12) throw InvalidInputError("wrinkle field: no mesh triangles near a landmark");
        const Eigen::Matrix2d M = DQ * QQ.inverse();
        if (std::abs(M.determinant()) < 1e-14) throw InvalidInputError("wrinkle field: degenerate UV layout around the face");
        return {uv, M};
    }
    /// Face-frame mm coordinates of landmark set `ids` in the local frame `fr`.
    Eigen::Vector2d inFrame(const LocalFrame& fr, const std::vector<int>& ids) const {
        Eigen::Vector2d uv = Eigen::Vector2d::Zero();
        for (int i : ids) uv += vertexUv_[lm_[i]];
        return fr.M.inverse() * (uv / ids.size() - fr.uv);
    }

private:
    const FaceMesh& mesh_;
    Eigen::MatrixX3d P_;
    std::vector<Eigen::Vector2d> vertexUv_;
    std::vector<int> lm_;
    Eigen::Vector3d ex_, ey_;
};

/// pixel -> local face mm for an image of size S: uv = ((x + .5)/S, 1 - (y + .5)/S).
detail::PixelToMm pixelMap(const LocalFrame& fr, int S) {
    const Eigen::Matrix2d Minv = fr.M.inverse();
    Eigen::Matrix2d Puv;
    Puv << 1.0 / S, 0, 0, -1.0 / S;
    const Eigen::Vector2d c(0.5 / S, 1.0 - 0.5 / S);
    detail::PixelToMm m;
    m.A = Minv * Puv;
    m.b = Minv * (c - fr.uv);
    return m;
}

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

}  // namespace

WrinkleField generateWrinkleField(const FaceMesh& mesh, const std::vector<int>& lm, const WrinkleFieldOptions& o) {
    if (!mesh.hasUvs()) throw InvalidInputError("wrinkle field: the mesh has no UVs");
    if (lm.size() < 68) throw InvalidInputError("wrinkle field: need 68 landmark vertices, got " + std::to_string(lm.size()));
    for (int i : lm)
        if (i < 0 || i >= mesh.numVertices()) throw InvalidInputError("wrinkle field: landmark vertex out of range");
    if (o.size < 64 || o.size > 8192) throw InvalidInputError("wrinkle field: size must be 64..8192");
    if (!(o.minDepthMm > 0) || o.maxDepthMm < o.minDepthMm || !(o.minWidthMm > 0) || o.maxWidthMm < o.minWidthMm)
        throw InvalidInputError("wrinkle field: depth and width ranges must be positive and ordered");
    const FaceFrames frames(mesh, lm);
    detail::Rng rng(o.seed);
    const int S = o.size;
    WrinkleField wf;
    for (int k = 0; k < 4; ++k) wf.familyHeightMm.push_back(cv::Mat(S, S, CV_32F, cv::Scalar(0)));
    wf.mask = cv::Mat(S, S, CV_8U, cv::Scalar(0));
    auto depth = [&](double lo, double hi) { return o.minDepthMm + (o.maxDepthMm - o.minDepthMm) * rng.uniform(lo, hi); };
    auto width = [&](double lo, double hi) { return o.minWidthMm + (o.maxWidthMm - o.minWidthMm) * rng.uniform(lo, hi); };
    auto add = [&](WrinkleFamily fam, const LocalFrame& fr, const std::vector<Eigen::Vector2d>& line, double d, double w) {
        Wrinkle rec;
        rec.family = fam;
        if (detail::rasterFurrow(wf.familyHeightMm[static_cast<int>(fam)], wf.mask, pixelMap(fr, S), line, d, w, o.sharpness, rec))
            wf.wrinkles.push_back(rec);
    };

    // Forehead: gently arched, wavy horizontal lines above the brow peaks.
    {
        const LocalFrame fr = frames.at({19, 24}, 25.0);
        const double browHalf = 0.5 * std::abs(frames.inFrame(fr, {24}).x() - frames.inFrame(fr, {19}).x());
        for (int i = 0; i < o.foreheadLines; ++i) {
            const double y0 = 12.0 + 8.0 * i + rng.uniform(-1.5, 1.5);
            const double half = browHalf * rng.uniform(0.8, 1.15) * (1.0 - 0.08 * i);
            const double shift = rng.uniform(-6, 6), phase = rng.uniform(0, 6.28), arch = rng.uniform(4, 8);
            std::vector<Eigen::Vector2d> line;
            for (double x = -half; x <= half; x += 1.0) {
                const double r = x / std::max(half, 1.0);
                line.emplace_back(x + shift, y0 + arch * (1 - r * r) * 0.5 + 1.2 * std::sin(x / 12.0 + phase));
            }
            const double d = depth(0.3, 1.0), w = width(0.3, 1.0);
            add(WrinkleFamily::Forehead, fr, line, d, w);
        }
    }
    // Crow's feet: a fan at each outer eye corner (36 = subject's right, 45 = left).
    for (int side = 0; side < 2; ++side) {
        const int corner = side == 0 ? 36 : 45;
        const double out = side == 0 ? -1.0 : 1.0;  // away from the face centre along X
        const LocalFrame fr = frames.at({corner}, 10.0);
        for (int i = 0; i < o.crowsFeetPerEye; ++i) {
            const double spread = o.crowsFeetPerEye > 1 ? -30.0 + 60.0 * i / (o.crowsFeetPerEye - 1) : 0.0;
            const double ang = (spread + rng.uniform(-6, 6)) * M_PI / 180.0;
            const Eigen::Vector2d dir(out * std::cos(ang), std::sin(ang));
            const double len = rng.uniform(12, 20);
            const Eigen::Vector2d a = Eigen::Vector2d(out * 4.0, 0) + dir * 2.0, b = a + dir * len;
            const Eigen::Vector2d c = 0.5 * (a + b) + Eigen::Vector2d(-dir.y(), dir.x()) * rng.uniform(-2, 2);
            const double d = depth(0.0, 0.5), w = width(0.0, 0.5);
            add(WrinkleFamily::CrowsFeet, fr, detail::bezier(a, c, b), d, w);
        }
    }
    // Frown lines: near-vertical lines between the inner brow ends.
    {
        const LocalFrame fr = frames.at({21, 22}, 10.0);
        for (int i = 0; i < o.frownLines; ++i) {
            const double side = (i % 2 == 0) ? -1.0 : 1.0;
            const double x = side * (3.5 + 2.0 * (i / 2) + rng.uniform(0, 1.5));
            const double ya = -9 + rng.uniform(-2, 2);
            const double xb = x + side * rng.uniform(1, 4);
            const double yb = 12 + rng.uniform(-2, 4);
            const Eigen::Vector2d a(x, ya), b(xb, yb);
            const double d = depth(0.2, 0.9), w = width(0.2, 0.8);
            add(WrinkleFamily::Frown, fr, detail::bezier(a, 0.5 * (a + b) + Eigen::Vector2d(-side * 1.0, 0), b), d, w);
        }
    }
    // Nasolabial folds: from beside the nose wing curving to beside and below the mouth corner.
    if (o.nasolabial) {
        for (int side = 0; side < 2; ++side) {
            const int wing = side == 0 ? 31 : 35, mouth = side == 0 ? 48 : 54;
            const double out = side == 0 ? -1.0 : 1.0;
            const LocalFrame fr = frames.at({wing, mouth}, 25.0);
            const Eigen::Vector2d pw = frames.inFrame(fr, {wing}), pm = frames.inFrame(fr, {mouth});
            const Eigen::Vector2d a = pw + Eigen::Vector2d(out * 6.0, 1.0);
            const Eigen::Vector2d b = pm + Eigen::Vector2d(out * 7.0, -12.0 + rng.uniform(-2, 2));
            const Eigen::Vector2d c = 0.5 * (a + b) + Eigen::Vector2d(out * rng.uniform(7, 10), 0);
            const double d = depth(0.6, 1.0), w = width(0.6, 1.0);
            add(WrinkleFamily::Nasolabial, fr, detail::bezier(a, c, b), d, w);
        }
    }
    wf.poresMm = detail::poreNoise(cv::Size(S, S), o.poreAmplitudeMm, rng);
    wf.heightMm = composeWrinkleHeight(wf, Eigen::Vector4d::Ones());
    for (int k = 0; k < 4; ++k) {
        cv::Rect box;
        for (const auto& w : wf.wrinkles)
            if (static_cast<int>(w.family) == k) box = box.area() == 0 ? w.box : (box | w.box);
        if (box.area() > 0) wf.regions.push_back({static_cast<WrinkleFamily>(k), box});
    }
    const LocalFrame centre = frames.at({27, 30}, 25.0);
    const detail::PixelToMm pm = pixelMap(centre, S);
    wf.mmPerPixelU = pm.A.col(0).norm();
    wf.mmPerPixelV = pm.A.col(1).norm();
    return wf;
}

Eigen::Vector4d wrinkleActivation(const std::vector<std::string>& names, const Eigen::VectorXd& weights, double rest) {
    if (static_cast<Eigen::Index>(names.size()) != weights.size())
        throw InvalidInputError("wrinkleActivation: names and weights differ in length");
    static const std::vector<std::vector<std::string>> keys{
        {"browraiser", "browinnerup", "browouterup"},
        {"smile", "grin", "cheeksquint", "eyesquint", "cheekraiser"},
        {"browlower", "browdown"},
        {"smile", "grin", "nosesneer", "mouthupperup"}};
    Eigen::Vector4d a;
    for (int f = 0; f < 4; ++f) {
        double m = 0;
        for (size_t i = 0; i < names.size(); ++i) {
            const std::string n = lower(names[i]);
            for (const auto& k : keys[f])
                if (n.find(k) != std::string::npos) m = std::max(m, std::clamp(weights[i], 0.0, 1.0));
        }
        a[f] = rest + (1.0 - rest) * m;
    }
    return a;
}

cv::Mat composeWrinkleHeight(const WrinkleField& field, const Eigen::Vector4d& activation) {
    if (field.familyHeightMm.size() != 4) throw InvalidInputError("composeWrinkleHeight: field has no family layers");
    cv::Mat h = field.poresMm.empty() ? cv::Mat(field.familyHeightMm[0].size(), CV_32F, cv::Scalar(0)) : field.poresMm.clone();
    for (int k = 0; k < 4; ++k) h += activation[k] * field.familyHeightMm[k];
    return h;
}

nlohmann::json toJson(const WrinkleField& f) {
    nlohmann::json j;
    j["size"] = f.heightMm.cols;
    j["mmPerPixelU"] = f.mmPerPixelU;
    j["mmPerPixelV"] = f.mmPerPixelV;
    j["wrinkles"] = nlohmann::json::array();
    for (const auto& w : f.wrinkles) {
        nlohmann::json line = nlohmann::json::array();
        for (const auto& p : w.polyline) line.push_back({p.x(), p.y()});
        j["wrinkles"].push_back({{"family", toString(w.family)},
                                 {"depthMm", w.depthMm},
                                 {"widthMm", w.widthMm},
                                 {"lengthMm", w.lengthMm},
                                 {"box", {w.box.x, w.box.y, w.box.width, w.box.height}},
                                 {"polyline", line}});
    }
    j["regions"] = nlohmann::json::array();
    for (const auto& r : f.regions)
        j["regions"].push_back({{"family", toString(r.family)}, {"box", {r.box.x, r.box.y, r.box.width, r.box.height}}});
    return j;
}

}  // namespace wrinkle
