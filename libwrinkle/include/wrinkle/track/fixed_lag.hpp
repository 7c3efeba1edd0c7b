/// \file track/fixed_lag.hpp
/// Fixed-lag smoothing of a tracker's output: the result of frame t is published when
/// frame t + lagFrames has been tracked, its blendshape weights averaged over the tracked
/// frames from t - lagFrames to t + lagFrames (centred). The price is lagFrames frames of
/// latency (33 ms per frame at 30 fps). The depth noise is new in every frame while most
/// weights move little over a few frames; a centred window averages the noise without the
/// lag of a one-sided (causal) average. A plain box also blurs the shapes that move fast and
/// are well seen (jawOpen in speech); weightSigma > 0 weights each frame's value of shape i by
/// exp(-0.5 ((alpha_j,i - alpha_t,i) / weightSigma)^2) (a bilateral filter in time), so that a
/// shape whose weight changes by more than the noise over the window keeps its own value.
/// Measured on track_bench --real-exact-only --sparsity 0 --rgb-landmarks --lag L (README).
#pragma once

#include <deque>
#include <memory>

#include "wrinkle/rig.hpp"
#include "wrinkle/track/tracker.hpp"

namespace wrinkle {
namespace track_detail {
struct ColumnRuns;
}

/// Options of FixedLagSmoother.
struct FixedLagOptions {
    int lagFrames = 2;         ///< frames of latency; 0 = results pass through unchanged
    double weightSigma = 0.08; ///< > 0: the bilateral weighting above (unit weight); 0 = a plain box
};

/// Feed it each Tracker::track() result in order; it hands back the results lagFrames
/// frames later. One stream per instance (like Tracker).
class FixedLagSmoother {
public:
    /// `rig` (copied; the tracker's): every published result's vertices are rebuilt from its
    /// smoothed weights, E = N + sum a_i B_i (rig units, float sums over the shapes' nonzero
    /// stretches, as Tracker's), so the tracker need not reconstruct (TrackerOptions::reconstruct
    /// = false saves that cost). Without it a box averages the results' vertices like the
    /// weights (E is linear in them) and the bilateral weighting leaves them the frame's own.
    /// Throws InvalidInputError when lagFrames < 0, weightSigma < 0 or the rig is invalid.
    explicit FixedLagSmoother(const FixedLagOptions& options = {}, const Rig* rig = nullptr);

    /// Pushes the newest frame's result. Returns true and fills `out` with the result of the
    /// frame lagFrames before it (its pose, status and timings as tracked, its weights and
    /// vertices smoothed over the tracked frames within lagFrames on both sides); false while
    /// fewer than lagFrames + 1 frames were pushed. A frame that was not tracked keeps its
    /// (held) weights and is left out of its neighbours' averages.
    bool push(TrackResult r, TrackResult& out);
    /// After the last frame: the next frame still held back (its window cut at the end of the
    /// stream), or false when none is left. Call until false.
    bool flush(TrackResult& out);
    /// Forgets every frame held (call with Tracker::reset(), or at a cut in the stream).
    void reset();
    const FixedLagOptions& options() const { return opt_; }

private:
    TrackResult publish(std::size_t centre);
    FixedLagOptions opt_;
    bool haveRig_ = false;
    Eigen::VectorXf neutral_; // 3V, rig units
    Eigen::MatrixXf deltas_;  // 3V x n, rig units (x, y, z of each vertex in turn)
    std::shared_ptr<track_detail::ColumnRuns> runs_;  // deltas_' nonzero stretches
    std::deque<TrackResult> window_;  // the last frames, oldest first: up to 2 lag + 1
    std::size_t centre_ = 0;          // index in window_ of the next frame to publish
};

}  // namespace wrinkle
