// Tracking with a rig built by the pipeline (issue 9 "must show": the tracked rig
// is not given exactly), shared by tests/track_pipeline_test.cpp and track_bench
// --pipeline. A face-lab person (the built-in face, wider, longer nose) is
// captured as scan sets (5 head poses per held expression, Kinect noise), the rig
// is rebuilt from those captures by buildRig (the `face-track build-rig` library
// path, template = the default built-in face), and a rendered Kinect-noise
// performance of the TRUE person is tracked with the BUILT rig, with the true rig
// and with the (non-personal) template rig. Errors against the truth: weights by
// expression name, and the tracked posed mesh against the true posed mesh on the
// face evaluation vertices (same grid topology), mm; the first 5 frames (depth
// smoothing window) are not scored.
#pragma once

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "rig_fixtures.hpp"
#include "test_support.hpp"
#include "track_sequence.hpp"
#include "wrinkle/track/tracker.hpp"

namespace wrinkle::test {

struct PipelineRigOptions {
    int columns = 81, rows = 67;  // grid of the person and the template
    std::vector<std::string> expressions{"smile", "mouthOpen", "browRaiser", "cheekBlow", "jawLeft"};
    int framesPerView = 1;        // scan frames per head pose
    int frames = 60;              // performance length
    double fastTurnDeg = 20;
    TrackerOptions tracker;       // used for all three rigs
    double landmarkNoisePx = -1;  // >= 0: frames carry 2D landmarks (set tracker.landmarkWeight to use them)
};

struct RigTrackScore {
    double weightMae = 0, vertexMm = 0;
    int flagged = 0;
};

struct PipelineRigResult {
    bool built = false;
    std::string buildReport;
    double buildSeconds = 0;      // rendering the captures + buildRig
    RigTrackScore truth, pipeline, templ;
};

inline RigTrackScore trackWithRig(const Performance& perf, const RigCase& c, const Rig& rig, const TrackerOptions& to,
                                  const char* label) {
    std::vector<int> map(rig.numShapes());
    for (int i = 0; i < rig.numShapes(); ++i) map[i] = c.truth.find(rig.names[i]);
    Tracker tracker(rig, to);
    RigTrackScore s;
    int scored = 0;
    Eigen::VectorXd perShape = Eigen::VectorXd::Zero(c.truth.numShapes());
    const double m = 0.001;  // both rigs in mm
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult r = tracker.track(perf.frame(i));
        s.flagged += r.tracked ? 0 : 1;
        if (i < 5) continue;
        const Eigen::VectorXd wt = perf.weights(i);
        Eigen::VectorXd w = Eigen::VectorXd::Zero(c.truth.numShapes());
        for (int k = 0; k < rig.numShapes(); ++k)
            if (map[k] >= 0) w[map[k]] = r.weights[k];
        s.weightMae += (w - wt).cwiseAbs().mean();
        perShape += (w - wt).cwiseAbs();
        const Eigen::MatrixX3d Et = c.truth.reconstruct(wt), Ee = rig.reconstruct(r.weights);
        const Pose pt = perf.pose(i);
        double sum = 0;
        for (int v : c.evalVertices) sum += (r.pose * (m * Ee.row(v).transpose()) - pt * (m * Et.row(v).transpose())).norm();
        s.vertexMm += 1000 * sum / c.evalVertices.size();
        ++scored;
    }
    s.weightMae /= std::max(1, scored);
    s.vertexMm /= std::max(1, scored);
    std::printf("  %-30s weight MAE %.4f, face vertex error %.3f mm, flagged %d of %d; per shape:", label, s.weightMae,
                s.vertexMm, s.flagged, perf.size());
    for (int k = 0; k < c.truth.numShapes(); ++k)
        std::printf(" %s %.3f", c.truth.names[k].c_str(), perShape[k] / std::max(1, scored));
    std::printf("\n");
    return s;
}

inline PipelineRigResult runPipelineRigCase(const PipelineRigOptions& o) {
    PipelineRigResult res;
    const auto t0 = std::chrono::steady_clock::now();
    const RigCase c = builtinCase(o.columns, o.rows, o.expressions);
    const auto dir = tempDir("track_pipeline_rig");
    ScanSetOptions scan;
    scan.framesPerView = o.framesPerView;
    writeCaptures(c, dir.string(), scan);
    const RigBuildResult built = buildRig(c.templ, dir.string());
    std::filesystem::remove_all(dir);
    res.buildSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.buildReport = built.report();
    res.built = built.rig.numShapes() == c.truth.numShapes();
    if (!res.built) return res;
    PerformanceOptions po;
    po.frames = o.frames;
    po.activeShapes = c.truth.numShapes();  // every expression moves
    po.fastTurnDeg = o.fastTurnDeg;
    po.landmarkNoisePx = o.landmarkNoisePx;
    const Performance perf(c.truth, po);
    std::printf("pipeline rig (%dx%d grid, %zu expressions, %d scan frames per view, %d-frame performance, %.0f deg turn):\n",
                o.columns, o.rows, o.expressions.size(), o.framesPerView, o.frames, o.fastTurnDeg);
    res.truth = trackWithRig(perf, c, c.truth, o.tracker, "true rig:");
    res.pipeline = trackWithRig(perf, c, built.rig, o.tracker, "built rig (pipeline):");
    res.templ = trackWithRig(perf, c, rigForExpressions(c.templ.rig, c.truth.names), o.tracker,
                             "template rig (not personal):");
    std::printf("  rig build %.1f s with rendering (%s)\n", res.buildSeconds, res.buildReport.c_str());
    return res;
}

}  // namespace wrinkle::test
