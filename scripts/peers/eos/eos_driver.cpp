// A driver for the peer eos (patrikhuber/eos, Apache-2.0; header-only; built outside the
// repository by scripts/peers/eos/make-peer.sh, never part of libwrinkle's build): eos's
// fit_shape_and_pose() (scaled-orthographic camera, linear identity fit, NNLS blendshapes, the
// front contour from a model contour and the occluding one from the edge topology) on the 68
// landmarks face_fit_scan_bench --dump writes, with the ICT model it exports (ict_model.bin).
// Usage: eos_driver DUMPDIR [--iterations N] [--no-expr] [--no-crop] [--lambda L | --lambda-scale S]
//                   [--tag T] NAME...
// Writes DUMPDIR/NAME.eos[_noexpr]T.obj: the full ICT face rebuilt from eos's coefficients (model
// frame and units), for face_fit_scan_bench --score-lps / --score-ict.
// --lambda: eos's lambda_identity (default: the prior our fit uses, see below; eos's example uses 30).
// --no-expr: one zero blendshape instead of the model's expressions (eos's NNLS blendshape fit has
// no prior, so 55 blendshapes against 68 landmarks overfit).
#include "eos/core/Landmark.hpp"
#include "eos/core/LandmarkMapper.hpp"
#include "eos/fitting/fitting.hpp"
#include "eos/morphablemodel/Blendshape.hpp"
#include "eos/morphablemodel/EdgeTopology.hpp"
#include "eos/morphablemodel/MorphableModel.hpp"

#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <vector>

using namespace eos;

struct Model {
    int V = 0, F = 0, K = 0, E = 0;
    Eigen::VectorXd neutral;
    std::vector<std::array<int, 3>> tris;
    std::vector<Eigen::VectorXd> id, expr;
    std::vector<int> lm;
    double mmPerUnit = 0, idSigma = 0, exprSigma = 0, lmSigma = 0;
};

Model readModel(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error(path + ": cannot open");
    auto i32 = [&] { int v; f.read(reinterpret_cast<char*>(&v), 4); return v; };
    auto f64 = [&] { double v; f.read(reinterpret_cast<char*>(&v), 8); return v; };
    Model m;
    m.V = i32(); m.F = i32(); m.K = i32(); m.E = i32();
    auto vec = [&] { Eigen::VectorXd x(3 * m.V); for (int i = 0; i < 3 * m.V; ++i) x[i] = f64(); return x; };
    m.neutral = vec();
    for (int t = 0; t < m.F; ++t) { int a = i32(), b = i32(), c = i32(); m.tris.push_back({a, b, c}); }
    for (int k = 0; k < m.K; ++k) m.id.push_back(vec());
    for (int k = 0; k < m.E; ++k) m.expr.push_back(vec());
    for (int i = 0; i < 68; ++i) m.lm.push_back(i32());
    m.mmPerUnit = f64(); m.idSigma = f64(); m.exprSigma = f64(); m.lmSigma = f64();
    if (!f) throw std::runtime_error(path + ": truncated");
    return m;
}

// Edge topology (1-based, 0 = boundary) from the triangles.
morphablemodel::EdgeTopology edgeTopology(const Model& m, std::vector<std::vector<int>>& nbr) {
    std::map<std::pair<int, int>, std::vector<int>> edges;
    for (int t = 0; t < m.F; ++t)
        for (int c = 0; c < 3; ++c) {
            int a = m.tris[t][c], b = m.tris[t][(c + 1) % 3];
            edges[{std::min(a, b), std::max(a, b)}].push_back(t);
        }
    morphablemodel::EdgeTopology et;
    nbr.assign(m.V, {});
    for (const auto& [e, faces] : edges) {
        nbr[e.first].push_back(e.second);
        nbr[e.second].push_back(e.first);
        std::array<int, 2> af{0, 0};
        if (faces.size() == 2) af = {faces[0] + 1, faces[1] + 1};
        else af = {0, faces[0] + 1};
        et.adjacent_faces.push_back(af);
        et.adjacent_vertices.push_back({e.first + 1, e.second + 1});
    }
    return et;
}

// Shortest edge path (Euclidean edge lengths on the mean face) from a to b, a included, b not.
std::vector<int> path(const Model& m, const std::vector<std::vector<int>>& nbr, int a, int b) {
    auto P = [&](int v) { return Eigen::Vector3d(m.neutral[3 * v], m.neutral[3 * v + 1], m.neutral[3 * v + 2]); };
    std::vector<double> d(m.V, 1e30);
    std::vector<int> prev(m.V, -1);
    std::priority_queue<std::pair<double, int>, std::vector<std::pair<double, int>>, std::greater<>> q;
    d[a] = 0;
    q.push({0, a});
    while (!q.empty()) {
        auto [dv, v] = q.top();
        q.pop();
        if (dv > d[v]) continue;
        if (v == b) break;
        for (int w : nbr[v]) {
            const double nd = dv + (P(v) - P(w)).norm();
            if (nd < d[w]) d[w] = nd, prev[w] = v, q.push({nd, w});
        }
    }
    std::vector<int> out;
    for (int v = prev[b]; v != -1; v = prev[v]) out.push_back(v);
    std::reverse(out.begin(), out.end());
    return out;
}

int main(int argc, char** argv) {
    if (argc < 3) { std::fprintf(stderr, "usage: eos_driver DUMPDIR [--iterations N] [--no-expr] [--lambda-scale S] NAME...\n"); return 2; }
    const std::string dir = argv[1];
    int iterations = 5;
    bool noExpr = false, noCrop = false;
    double lambdaScale = 1.0, lambdaFixed = 0;
    std::string tag;
    std::vector<std::string> names;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--iterations") iterations = std::atoi(argv[++i]);
        else if (a == "--no-expr") noExpr = true;
        else if (a == "--no-crop") noCrop = true;
        else if (a == "--lambda-scale") lambdaScale = std::atof(argv[++i]);
        else if (a == "--lambda") lambdaFixed = std::atof(argv[++i]);
        else if (a == "--tag") tag = argv[++i];
        else names.push_back(a);
    }
    const Model full = readModel(dir + "/ict_model.bin");
    // eos's models (SFM, BFM) are face-only meshes in mm, and its occluding-edge threshold
    // (180 x the ortho scale, squared px) assumes mm: give it the ICT face the same way, cropped to
    // the face (no ears, scalp, neck: in front of the jaw's ear-level landmarks less 10 mm, from
    // 15 mm below the chin to 40 mm above the brows) and scaled to mm. The full face is rebuilt
    // from the fitted coefficients afterwards.
    auto FP = [&](int v, int c) { return full.neutral[3 * v + c]; };
    const double u = 1.0 / full.mmPerUnit;  // model units per mm
    const double zCut = std::min(FP(full.lm[0], 2), FP(full.lm[16], 2)) - 10 * u;
    const double yLo = FP(full.lm[8], 1) - 15 * u, yHi = std::max(FP(full.lm[19], 1), FP(full.lm[24], 1)) + 40 * u;
    std::vector<int> keep(full.V, -1), orig;
    for (int v = 0; v < full.V; ++v)
        if (noCrop || (FP(v, 2) >= zCut && FP(v, 1) >= yLo && FP(v, 1) <= yHi)) keep[v] = int(orig.size()), orig.push_back(v);
    for (int v : full.lm)
        if (keep[v] < 0) keep[v] = int(orig.size()), orig.push_back(v);
    Model m;
    m.V = int(orig.size()); m.K = full.K; m.E = full.E;
    m.mmPerUnit = full.mmPerUnit; m.idSigma = full.idSigma; m.exprSigma = full.exprSigma; m.lmSigma = full.lmSigma;
    auto sub = [&](const Eigen::VectorXd& x) {
        Eigen::VectorXd y(3 * m.V);
        for (int i = 0; i < m.V; ++i) y.segment<3>(3 * i) = x.segment<3>(3 * orig[i]) * full.mmPerUnit;
        return y;
    };
    m.neutral = sub(full.neutral);
    for (auto& t : full.tris)
        if (keep[t[0]] >= 0 && keep[t[1]] >= 0 && keep[t[2]] >= 0) m.tris.push_back({keep[t[0]], keep[t[1]], keep[t[2]]});
    m.F = int(m.tris.size());
    for (auto& x : full.id) m.id.push_back(sub(x));
    for (auto& x : full.expr) m.expr.push_back(sub(x));
    for (int v : full.lm) m.lm.push_back(keep[v]);
    // shape model: the identity modes I_k as the rescaled basis at the fit's prior std:
    // orthonormal column I_k / |I_k|, eigenvalue (sigma |I_k|)^2, so eos's coefficient a_k ~ N(0, 1)
    // is our c_k / sigma.
    Eigen::MatrixXf basis(3 * m.V, m.K);
    Eigen::VectorXf eig(m.K);
    for (int k = 0; k < m.K; ++k) {
        const double n = m.id[k].norm();
        basis.col(k) = (m.id[k] / n).cast<float>();
        eig[k] = float(std::pow(m.idSigma * n, 2));
    }
    const morphablemodel::PcaModel shape(m.neutral.cast<float>(), basis, eig, m.tris);
    morphablemodel::Blendshapes bs;
    for (int k = 0; k < m.E; ++k) bs.push_back({"e" + std::to_string(k), m.expr[k].cast<float>()});
    if (noExpr) bs = {{"zero", Eigen::VectorXf::Zero(3 * m.V)}};
    const morphablemodel::MorphableModel mm(shape, bs, morphablemodel::PcaModel());
    // landmark mapping: iBUG 9 (chin) and 18-68 (inner) to the model's detector landmark vertices,
    // as our fit uses them; 1-8 / 10-17 are the contour landmarks
    std::unordered_map<std::string, std::string> map;
    map["9"] = std::to_string(m.lm[8]);
    for (int i = 17; i < 68; ++i) map[std::to_string(i + 1)] = std::to_string(m.lm[i]);
    const core::LandmarkMapper mapper(map);
    std::vector<std::vector<int>> nbr;
    const morphablemodel::EdgeTopology et = edgeTopology(m, nbr);
    // the model contour (derived here): on each side the shortest edge path on the mean face through
    // the jaw landmark vertices from the ear-level one (iBUG 1 / 17) to the chin (9), chin excluded.
    fitting::ModelContour contour;
    for (int i = 0; i < 8; ++i) {
        auto r = path(m, nbr, m.lm[i], m.lm[i + 1]);
        contour.right_contour.insert(contour.right_contour.end(), r.begin(), r.end());
        auto l = path(m, nbr, m.lm[16 - i], m.lm[15 - i]);
        contour.left_contour.insert(contour.left_contour.end(), l.begin(), l.end());
    }
    fitting::ContourLandmarks cl;
    for (int i = 1; i <= 8; ++i) cl.right_contour.push_back(std::to_string(i));
    for (int i = 10; i <= 17; ++i) cl.left_contour.push_back(std::to_string(i));
    std::printf("eos model: %d of %d vertices (face crop, mm), %d identity modes (prior std %.2f), %zu blendshapes; contour %zu / %zu vertices\n",
                m.V, full.V, m.K, m.idSigma, bs.size(), contour.right_contour.size(), contour.left_contour.size());
    for (const std::string& name : names) {
        std::ifstream f(dir + "/" + name + ".lm");
        int w, h;
        f >> w >> h;
        core::LandmarkCollection<Eigen::Vector2f> lms;
        float x0 = 1e9f, x1 = -1e9f;
        for (int i = 0; i < 68; ++i) {
            float x, y;
            f >> x >> y;
            lms.push_back({std::to_string(i + 1), Eigen::Vector2f(x, y)});
            x0 = std::min(x0, x), x1 = std::max(x1, x);
        }
        if (!f) { std::printf("%s: bad landmark file\n", name.c_str()); continue; }
        // eos's cost: |r|^2 / 3 px^2 (its detector std sqrt(3)) + lambda |a|^2; ours: |r|^2 / s^2 + |a|^2
        // with s = landmarkSigma x the landmarks' box width, so lambda = s^2 / 3
        const double s = m.lmSigma * (x1 - x0);
        const float lambda = lambdaFixed > 0 ? float(lambdaFixed) : float(lambdaScale * s * s / 3.0);
        std::vector<float> pca, ex;
        std::vector<Eigen::Vector2f> used;
        const auto t0 = std::chrono::steady_clock::now();
        auto [mesh, rp] = fitting::fit_shape_and_pose(mm, lms, mapper, w, h, et, cl, contour, iterations, std::nullopt, lambda,
                                                      std::nullopt, std::nullopt, pca, ex, used);
        const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::string out = dir + "/" + name + (noExpr ? ".eos_noexpr" : ".eos") + tag + ".obj";
        {
            const Eigen::Matrix<float, 3, 4> P = fitting::get_3x4_affine_camera_matrix(rp, w, h);
            double r2 = 0;
            for (int i = 17; i < 68; ++i) {
                const auto& v = mesh.vertices[m.lm[i]];
                const Eigen::Vector3f p = P * Eigen::Vector4f(v[0], v[1], v[2], 1);
                r2 += (p.head<2>() - lms[i].coordinates).squaredNorm();
            }
            std::printf("  inner landmark RMS %.2f px, %zu correspondences\n", std::sqrt(r2 / 51), used.size());
        }
        Eigen::VectorXd X = full.neutral;
        for (int k = 0; k < full.K && k < int(pca.size()); ++k) X += double(pca[k]) * full.idSigma * full.id[k];
        if (!noExpr)
            for (int k = 0; k < full.E && k < int(ex.size()); ++k) X += double(ex[k]) * full.expr[k];
        std::ofstream o(out);
        for (int v = 0; v < full.V; ++v) o << "v " << X[3 * v] << " " << X[3 * v + 1] << " " << X[3 * v + 2] << "\n";
        for (const auto& t : full.tris) o << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
        if (!o) { std::printf("%s: cannot write\n", out.c_str()); return 1; }
        double en = 0, esum = 0;
        for (float a : ex) esum += a, en = std::max(en, double(a));
        const auto ypr = rp.get_yaw_pitch_roll();
        std::printf("%s: lambda %.2f, %.3f s, yaw %.1f pitch %.1f, |a| %.2f, expressions sum %.2f max %.2f -> %s\n", name.c_str(),
                    lambda, sec, ypr[0], ypr[1], Eigen::Map<Eigen::VectorXf>(pca.data(), long(pca.size())).norm(), esum, en,
                    out.c_str());
    }
    return 0;
}
