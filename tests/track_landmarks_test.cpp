// Tracker with 2D landmarks (paper 4.1: "features could be 3D sample points or 2D
// sparse features detected from RGB images"): shapes whose motion is mostly
// tangential to the skin are nearly invisible to point-to-plane depth terms, and
// the landmark term must recover them. Landmarks are the true projections of the
// rig's 68 landmark vertices plus 1 px Gaussian noise (a good detector).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "track_sequence.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/track/tracker.hpp"

using namespace wrinkle;

namespace {

Rig smallFace() {
    FaceLabOptions o;
    o.columns = 81;
    o.rows = 67;
    return builtinFace(o);
}

struct Score {
    test::TrackScore all;
    double activeMae = 0;  // mean |error| of the moving shapes only
};

Score track(const Rig& rig, const test::PerformanceOptions& po, const TrackerOptions& to, const char* label) {
    test::Performance perf(rig, po);
    Tracker tracker(rig, to);
    Score s;
    int count = 0;
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult r = tracker.track(perf.frame(i));
        s.all.add(perf, i, r, i >= 5);  // the first frames fill the depth smoothing window
        if (i < 5) continue;
        for (int a : perf.activeShapes()) s.activeMae += std::abs(r.weights[a] - perf.weights(i)[a]), ++count;
    }
    s.all.finish();
    s.activeMae /= std::max(1, count);
    std::printf("%-18s weight MAE %.4f (moving shapes %.4f), vertex %.3f mm, pose %.3f mm / %.3f deg, flagged %d\n", label,
                s.all.weightMae, s.activeMae, s.all.vertexMm, s.all.translationMm, s.all.rotationDeg, s.all.flagged);
    return s;
}

}  // namespace

TEST(TrackerLandmarks, LandmarksRecoverShapesThatDepthBarelySees) {
    const Rig rig = smallFace();
    // smile and grin are 0.91 collinear in depth (grin's extra is lip parting, along
    // the surface); mouthLeft moves the lips sideways (0.39 mm rms normal motion per
    // unit); eyeBlinkLeft moves the lid 4 mm down, 0.11 mm rms along the normals.
    // Measured: moving-shape weight error 0.209 -> 0.096, all shapes 0.045 -> 0.024,
    // vertex 0.54 -> 0.34 mm, rotation 0.33 -> 0.20 deg.
    test::PerformanceOptions po;
    po.frames = 60;
    po.fastTurnDeg = 0;
    po.shapes = {rig.find("grin"), rig.find("mouthLeft"), rig.find("eyeBlinkLeft")};
    po.landmarkNoisePx = 1.0;
    TrackerOptions depthOnly;
    TrackerOptions withLandmarks;
    withLandmarks.landmarkWeight = 0.1;
    const auto d = track(rig, po, depthOnly, "depth only:");
    const auto l = track(rig, po, withLandmarks, "depth + landmarks:");
    EXPECT_EQ(d.all.flagged, 0);
    EXPECT_EQ(l.all.flagged, 0);
    EXPECT_LT(l.activeMae, 0.7 * d.activeMae);
    EXPECT_LT(l.all.weightMae, 0.7 * d.all.weightMae);
    EXPECT_LT(l.all.weightMae, 0.04);
    EXPECT_LT(l.all.vertexMm, 0.8 * d.all.vertexMm);
    EXPECT_LT(l.all.rotationDeg, 0.85 * d.all.rotationDeg);
    // Frames without landmarks (a detector miss) or with a wrong count fall back to depth.
    test::PerformanceOptions none = po;
    none.landmarkNoisePx = -1;
    const auto n = track(rig, none, withLandmarks, "weight, no marks:");
    EXPECT_NEAR(n.all.weightMae, d.all.weightMae, 1e-12);
}
