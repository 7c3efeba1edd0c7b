// Face-lab round trip for the displace module, the wrinkle-synth pipeline test,
// its CLI test and benchmark: a built-in face with known wrinkles rendered by a
// known camera, skin-patch exemplars, and scoring against the true wrinkled surface.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "wrinkle/exemplar/exemplar_crop.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/skin_patch.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/geometry/closest_point.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/render/renderer.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle::test {

struct FaceLabCaseOptions {
    int columns = 101, rows = 81;       ///< built-in face grid (about 8k vertices)
    int width = 480, height = 600;      ///< photo size
    double focalPx = 1150, distanceM = 0.55;  ///< about 0.48 mm per pixel on the face
    int fieldSize = 1024;               ///< true height image over the UV square
    std::uint64_t seed = 1;
};

struct FaceLabCase {
    WrinkleSynthInput input;            ///< photo, wrinkle-free mesh, camera, exemplars, landmark vertices
    cv::Mat trueHeightMm;               ///< UV-space true wrinkle height (mm)
    WrinkleField field;
};

/// Exemplars made from face-lab skin patches (0.25 mm/px, furrows like the wrinkle
/// field's), at the paper's six rotations; gradients from the patch's shaded photo.
inline ExemplarSet skinPatchExemplars(int size = 160, std::uint64_t seed = 7) {
    SkinPatchOptions so;
    so.size = size;
    so.wrinkles = 6;
    so.minDepthMm = 0.1;
    so.maxDepthMm = 1.0;
    so.minWidthMm = 0.6;
    so.maxWidthMm = 2.0;
    so.seed = seed;
    const SkinPatch p = makeSkinPatch(so);
    Exemplar e;
    e.name = "skinpatch";
    e.h = p.heightMm.clone();
    const cv::Mat g = gradientFromImage(p.photo);
    cv::Mat ch[2];
    cv::split(g, ch);
    e.gx = ch[0];
    e.gy = ch[1];
    e.mmPerPixel = p.mmPerPixel;
    ExemplarSet set;
    set.exemplars.push_back(e);
    for (double deg : {30.0, 60.0, 90.0, 120.0, 150.0}) set.exemplars.push_back(rotateExemplar(e, deg));
    return set;
}

inline FaceLabCase makeFaceLabCase(const FaceLabCaseOptions& o = {}) {
    FaceLabCase c;
    FaceLabOptions fo;
    fo.columns = o.columns;
    fo.rows = o.rows;
    fo.allExpressions = false;
    const Rig rig = builtinFace(fo);
    WrinkleFieldOptions wo;
    wo.size = o.fieldSize;
    wo.seed = o.seed;
    c.field = generateWrinkleField(rig.neutral, rig.landmarkVertices, wo);
    c.trueHeightMm = c.field.heightMm;
    Camera cam;
    cam.intrinsics.width = o.width;
    cam.intrinsics.height = o.height;
    cam.intrinsics.fx = cam.intrinsics.fy = o.focalPx;
    cam.intrinsics.cx = (o.width - 1) * 0.5;
    cam.intrinsics.cy = (o.height - 1) * 0.5;
    cam.worldToCamera = frontalHeadPose(rig, o.distanceM);
    RenderOptions ro;
    ro.heightMap = c.trueHeightMm;
    c.input.image = render(rig.neutral, cam, ro).rgb;
    c.input.mesh = rig.neutral;
    c.input.mesh.normals.resize(0, 3);
    c.input.mapping = ImageMapping::throughCamera(cam);
    c.input.exemplars = skinPatchExemplars();
    c.input.landmarkVertices = rig.landmarkVertices;
    c.input.name = "face-lab";
    return c;
}

/// Pipeline options for the face-lab case (defaults, with quick synthesis).
inline WrinkleSynthOptions faceLabOptions() {
    WrinkleSynthOptions o;
    o.synth.threads = 2;
    if (const char* e = std::getenv("WRINKLE_RT_ENRICH")) o.relitEnrichmentK = std::atoi(e);
    if (const char* e = std::getenv("WRINKLE_RT_BIN")) o.lightBinDeg = std::atof(e);
    if (const char* e = std::getenv("WRINKLE_RT_LIGHT")) o.light = parseLightMode(e);
    if (const char* e = std::getenv("WRINKLE_RT_EDGE")) o.displace.targetEdgePx = std::atof(e);
    if (const char* e = std::getenv("WRINKLE_RT_SMOOTH")) o.displace.smoothing.iterations = std::atoi(e);
    if (const char* e = std::getenv("WRINKLE_RT_TILE")) o.tilePx = std::atoi(e);
    if (const char* e = std::getenv("WRINKLE_RT_FLAT")) o.flattenRegions = std::atoi(e) != 0;
    if (const char* e = std::getenv("WRINKLE_RT_OUTLINE")) o.outlineMarginPx = std::atoi(e);
    return o;
}

struct RoundTripScore {
    int vertices = 0;                   ///< visible output vertices inside the detected regions' boxes
    double correlation = 0;             ///< Pearson, synthesized vs true height at those vertices
    double meanDistanceMm = 0, p95DistanceMm = 0;  ///< output surface to the true wrinkled surface
    double baselineMeanMm = 0, baselineP95Mm = 0;  ///< same for the unwrinkled (refined) mesh
    double maxOutsideMm = 0;            ///< largest displacement outside the neighbourhood
    double synthSpread = 0, trueSpread = 0;        ///< std of the heights at those vertices
    std::string report() const {
        char b[400];
        std::snprintf(b, sizeof b,
                      "round trip: %d region vertices, height correlation %.3f (spread %.3f vs true %.3f mm), "
                      "surface distance mean %.3f mm p95 %.3f mm (wrinkle-free mesh: %.3f / %.3f), max outside %.4f mm",
                      vertices, correlation, synthSpread, trueSpread, meanDistanceMm, p95DistanceMm, baselineMeanMm,
                      baselineP95Mm, maxOutsideMm);
        return b;
    }
};

inline RoundTripScore scoreRoundTrip(const FaceLabCase& c, const WrinkleSynthResult& r) {
    RoundTripScore s;
    const DisplaceResult& d = r.displace;
    const FaceMesh& ref = d.refined;
    const int nv = ref.numVertices();
    std::vector<Eigen::Vector2d> uv(nv, Eigen::Vector2d(NAN, NAN));
    for (int f = 0; f < ref.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(uv[ref.triangles(f, k)].x())) uv[ref.triangles(f, k)] = ref.uvs.row(ref.uvTriangles(f, k)).transpose();
    const cv::Mat& H = c.trueHeightMm;
    Eigen::VectorXd hTrue = Eigen::VectorXd::Zero(nv);
    Eigen::MatrixX3d truth = ref.vertices;
    for (int v = 0; v < nv; ++v) {
        const Eigen::Vector2d t = uvToTexel(uv[v], H.cols, H.rows);
        double h = sampleBilinear(H, t.x(), t.y());
        if (!std::isfinite(h)) h = 0;
        hTrue[v] = h;
        truth.row(v) += (h / d.mmPerUnit) * ref.normals.row(v);
    }
    const MeshClosestPoint cp(truth, ref.triangles);
    std::vector<double> dist, base;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int v = 0; v < nv; ++v) {
        if (!d.inNeighbourhood[v]) {
            s.maxOutsideMm = std::max(s.maxOutsideMm, (d.mesh.vertices.row(v) - ref.vertices.row(v)).norm() * d.mmPerUnit);
        }
        const Eigen::Vector2d& p = d.pixel[v];
        if (!std::isfinite(p.x())) continue;
        bool in = false;
        for (const auto& g : r.detect.regions) in = in || g.box.contains(cv::Point(int(std::lround(p.x())), int(std::lround(p.y()))));
        if (!in) continue;
        ++s.vertices;
        dist.push_back(cp.query(d.mesh.vertices.row(v).transpose()).distance * d.mmPerUnit);
        base.push_back(cp.query(ref.vertices.row(v).transpose()).distance * d.mmPerUnit);
        const double x = d.displacementMm[v], y = hTrue[v];
        sx += x; sy += y; sxx += x * x; syy += y * y; sxy += x * y;
    }
    if (s.vertices < 2) return s;
    const double n = s.vertices;
    const double vx = sxx / n - (sx / n) * (sx / n), vy = syy / n - (sy / n) * (sy / n);
    s.correlation = (sxy / n - sx * sy / (n * n)) / std::sqrt(std::max(1e-30, vx * vy));
    s.synthSpread = std::sqrt(std::max(0.0, vx));
    s.trueSpread = std::sqrt(std::max(0.0, vy));
    auto stats = [](std::vector<double> v, double& mean, double& p95) {
        mean = 0;
        for (double x : v) mean += x;
        mean /= double(v.size());
        std::sort(v.begin(), v.end());
        p95 = v[std::min(v.size() - 1, size_t(0.95 * double(v.size())))];
    };
    stats(dist, s.meanDistanceMm, s.p95DistanceMm);
    stats(base, s.baselineMeanMm, s.baselineP95Mm);
    return s;
}

}  // namespace wrinkle::test
