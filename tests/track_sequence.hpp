// A synthetic RGB-D performance for tracker tests and benchmarks: a rig rendered
// with Kinect-like depth noise along smooth weight and pose trajectories (with a
// fast head turn, expressions held and released), frames generated on demand.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "wrinkle/capture/frame.hpp"
#include "wrinkle/render/kinect_noise.hpp"
#include "wrinkle/render/renderer.hpp"
#include "wrinkle/rig.hpp"
#include "wrinkle/track/tracker.hpp"

namespace wrinkle::test {

struct PerformanceOptions {
    int frames = 300;
    double fps = 30.0;
    double distance = 0.7;        // m, head origin on the optical axis
    int activeShapes = 5;         // shapes that move
    double maxWeight = 0.9;
    double yawDeg = 15, pitchDeg = 8, rollDeg = 4;  // slow sway amplitudes
    double fastTurnDeg = 30;      // a fast yaw turn (and back) in the middle of the sequence
    double fastTurnSeconds = 0.5; // duration of the turn one way
    double translationMm = 20;
    bool noise = true;
    unsigned seed = 7;
    int dropEvery = 0;            // > 0: every n-th frame is delivered as kDropped
    std::vector<int> shapes;      // the shapes that move (empty: activeShapes chosen at random)
    double landmarkNoisePx = -1;  // >= 0: frames carry the rig's 2D landmarks (true projection + this Gaussian sigma)
};

class Performance {
public:
    Performance(const Rig& rig, const PerformanceOptions& o) : rig_(rig), o_(o) {
        std::mt19937 rng(o.seed);
        std::uniform_real_distribution<double> U(0, 1);
        std::vector<int> all(rig.numShapes());
        for (int i = 0; i < rig.numShapes(); ++i) all[i] = i;
        std::shuffle(all.begin(), all.end(), rng);
        active_.assign(all.begin(), all.begin() + std::min<int>(o.activeShapes, rig.numShapes()));
        if (!o.shapes.empty()) active_ = o.shapes;
        for (size_t a = 0; a < active_.size(); ++a) {
            phase_.push_back(U(rng) * 2 * M_PI);
            period_.push_back(1.5 + 2.5 * U(rng));
        }
        s_ = resolveMetresPerUnit(rig.neutral, 0.0);
    }

    int size() const { return o_.frames; }
    double time(int i) const { return 1.0 + i / o_.fps; }

    Eigen::VectorXd weights(int i) const {
        Eigen::VectorXd w = Eigen::VectorXd::Zero(rig_.numShapes());
        const double t = i / o_.fps;
        for (size_t a = 0; a < active_.size(); ++a) {
            // A raised sinusoid clipped at 0 and held flat near its peak: held and released.
            double v = std::sin(2 * M_PI * t / period_[a] + phase_[a]);
            v = std::clamp(1.3 * v, -1.0, 1.0);
            w[active_[a]] = o_.maxWeight * std::max(0.0, v);
        }
        return w;
    }

    Pose pose(int i) const {
        const double t = i / o_.fps, T = o_.frames / o_.fps;
        double yaw = o_.yawDeg * std::sin(2 * M_PI * t / 4.0);
        // Fast turn: smoothstep out and back, centred in the sequence.
        const double t0 = 0.5 * T - o_.fastTurnSeconds;
        if (t > t0 && t < t0 + 2 * o_.fastTurnSeconds) {
            const double x = (t - t0) / o_.fastTurnSeconds;  // 0..2
            const double y = x < 1 ? x : 2 - x;
            yaw += o_.fastTurnDeg * y * y * (3 - 2 * y);
        }
        const double pitch = o_.pitchDeg * std::sin(2 * M_PI * t / 3.1 + 1.0);
        const double roll = o_.rollDeg * std::sin(2 * M_PI * t / 5.3 + 2.0);
        const double d2r = M_PI / 180;
        Pose p = Pose::Identity();
        // Face the camera (rig y up, z out of the face -> camera y down, z forward), then turn.
        p.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal() *
                     (Eigen::AngleAxisd(yaw * d2r, Eigen::Vector3d::UnitY()) *
                      Eigen::AngleAxisd(pitch * d2r, Eigen::Vector3d::UnitX()) *
                      Eigen::AngleAxisd(roll * d2r, Eigen::Vector3d::UnitZ()))
                         .toRotationMatrix();
        const double tr = o_.translationMm * 1e-3;
        p.translation() = Eigen::Vector3d(tr * std::sin(2 * M_PI * t / 3.7), 0.5 * tr * std::sin(2 * M_PI * t / 2.9),
                                          o_.distance + tr * std::sin(2 * M_PI * t / 4.3));
        return p;
    }

    /// The rendered frame i (noisy depth, shaded rgb).
    Frame frame(int i, const Intrinsics& k = Intrinsics::kinect()) const {
        Frame f;
        f.index = i;
        f.timestamp = time(i);
        f.intrinsics = k;
        if (o_.dropEvery > 0 && i > 0 && i % o_.dropEvery == 0) {
            f.status = FrameStatus::kDropped;
            f.message = "test drop";
            return f;
        }
        Camera cam;
        cam.intrinsics = k;
        cam.worldToCamera = pose(i);
        const Eigen::MatrixX3d E = rig_.reconstruct(weights(i));
        const RenderResult rr = render(rig_.neutral, E, cam);
        f.rgb = rr.rgb;
        f.depth = o_.noise ? applyKinectNoise(rr.depth, rr.normals, k, KinectNoiseOptions{}, o_.seed * 100003u + i)
                           : rr.depth;
        if (o_.landmarkNoisePx >= 0) {  // a landmark detector's output: true projections + pixel noise
            std::mt19937 rng(o_.seed * 7919u + static_cast<unsigned>(i));
            std::normal_distribution<double> N(0.0, std::max(1e-9, o_.landmarkNoisePx));
            for (int v : rig_.landmarkVertices) {
                const Eigen::Vector3d p = cam.worldToCamera * (s_ * E.row(v).transpose());
                const Eigen::Vector2d e = o_.landmarkNoisePx > 0 ? Eigen::Vector2d(N(rng), N(rng)) : Eigen::Vector2d::Zero();
                f.landmarks.push_back(k.project(p) + e);
            }
        }
        return f;
    }

    /// Mean vertex distance in mm between the tracked and the true posed mesh.
    double vertexErrorMm(int i, const TrackResult& r) const {
        const Eigen::MatrixX3d Et = rig_.reconstruct(weights(i));
        const Eigen::MatrixX3d Ee = rig_.reconstruct(r.weights);
        const Pose pt = pose(i);
        double sum = 0;
        for (int v = 0; v < Et.rows(); ++v)
            sum += (r.pose * (s_ * Ee.row(v).transpose()) - pt * (s_ * Et.row(v).transpose())).norm();
        return 1000 * sum / Et.rows();
    }

    const std::vector<int>& activeShapes() const { return active_; }

private:
    const Rig& rig_;
    PerformanceOptions o_;
    std::vector<int> active_;
    std::vector<double> phase_, period_;
    double s_ = 0.001;
};

/// Accumulated accuracy figures of a tracked performance.
struct TrackScore {
    int frames = 0, flagged = 0, scored = 0;
    double weightMae = 0, vertexMm = 0, translationMm = 0, rotationDeg = 0, rawTranslationMm = 0, rawRotationDeg = 0;
    double maxTranslationMm = 0, maxRotationDeg = 0;

    void add(const Performance& p, int i, const TrackResult& r, bool score) {
        ++frames;
        if (!r.tracked) ++flagged;
        if (!score) return;
        ++scored;
        weightMae += (r.weights - p.weights(i)).cwiseAbs().mean();
        vertexMm += p.vertexErrorMm(i, r);
        const Pose gt = p.pose(i);
        const double tm = (r.pose.translation() - gt.translation()).norm() * 1000;
        const double rd = Eigen::AngleAxisd(r.pose.linear() * gt.linear().transpose()).angle() * 180 / M_PI;
        translationMm += tm;
        rotationDeg += rd;
        maxTranslationMm = std::max(maxTranslationMm, tm);
        maxRotationDeg = std::max(maxRotationDeg, rd);
        rawTranslationMm += (r.rawPose.translation() - gt.translation()).norm() * 1000;
        rawRotationDeg += Eigen::AngleAxisd(r.rawPose.linear() * gt.linear().transpose()).angle() * 180 / M_PI;
    }
    void finish() {
        if (scored == 0) return;
        for (double* v : {&weightMae, &vertexMm, &translationMm, &rotationDeg, &rawTranslationMm, &rawRotationDeg})
            *v /= scored;
    }
};

}  // namespace wrinkle::test
