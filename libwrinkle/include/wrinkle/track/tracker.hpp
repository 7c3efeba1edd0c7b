/// \file track/tracker.hpp
/// Real-time facial performance capture (paper 4.1, Eq. 2 and 3): per RGB-D frame,
/// temporal depth smoothing (the paper's k = 5) for the rigid head pose by projective
/// point-to-plane ICP warm-started from the last pose, then a few joint Gauss-Newton steps (on the raw frame) of the
/// pose and the blendshape weights 0 <= alpha <= 1 (NNLS on projective
/// point-to-plane correspondences + optional 2D landmarks + the mouth and eye
/// depth holes' edges (holeEdgeWeight), temporal smoothness,
/// ridge and L1 priors), a pose filter (double exponential by default, one-euro
/// optional); E = N + sum alpha_i B_i.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "wrinkle/capture/frame.hpp"
#include "wrinkle/capture/temporal_filter.hpp"
#include "wrinkle/registration/rigid_icp.hpp"
#include "wrinkle/rig.hpp"
#include "wrinkle/track/pose_filter.hpp"

namespace wrinkle {

/// Status bits of a tracked frame (TrackResult::status).
enum TrackStatus : unsigned {
    kTrackOk = 0,               ///< tracked normally
    kTrackInitialized = 1u << 0,///< (re-)initialized from a face crop this frame
    kTrackNoDepth = 1u << 1,    ///< dropped or corrupt frame
    kTrackNoFace = 1u << 2,     ///< no head found in the depth image
    kTrackTooFewPixels = 1u << 3,///< too few valid depth pixels around the face
    kTrackIcpDiverged = 1u << 4,///< rigid ICP failed (rmse, correspondences or pose jump)
    kTrackHeld = 1u << 5,       ///< output is the last good state (any failure above)
};

/// "ok", or '+'-joined names: "init", "no-depth", "no-face", "few-pixels", "icp-diverged", "held".
std::string trackStatusString(unsigned status);

/// Options of Tracker. Distances in metres unless noted; weights are unitless.
struct TrackerOptions {
    /// The temporal depth average (motion-gated; paper 4.1, k = 5 frames): it feeds the
    /// rigid ICP (the paper's purpose: a temporally smooth head pose), and the weight fit
    /// too only when smoothedDepthForWeights.
    TemporalFilterOptions smoothing;
    /// false (default): the weight fit (its point-to-plane rows, the joint pose-and-weights
    /// step, the hole-edge term) reads the current raw frame, whose noise its 3x3 depth
    /// windows (fitDepthRadiusPx) and priors average; the k-frame average lags a moving
    /// face there. true: it reads the smoothed depth like the ICP.
    bool smoothedDepthForWeights = false;
    ProjectiveIcpOptions icp = [] {
        ProjectiveIcpOptions o;
        o.iterations = {3, 3, 4};
        o.convergeTranslation = 5e-5;
        o.convergeRotationDeg = 5e-3;
        return o;
    }();                               ///< per-frame rigid ICP (warm start): few iterations per level
    ProjectiveIcpOptions initIcp = [] {
        ProjectiveIcpOptions o;
        o.iterations = {10, 10, 15};
        o.maxDistance = 0.03;
        return o;
    }();                               ///< ICP used for (re-)initialization
    PoseFilterOptions poseFilter;      ///< one-euro filter of the output pose
    int samples = 1500;                ///< rig vertices sampled for the weight fit
    /// Fit samples are drawn from the vertices whose rig-frame normal has z >= this
    /// (the rig faces +z, see initialRotation); < -1 = from all vertices (all of them
    /// too when fewer than `samples` qualify). A whole-head rig (ICT-FaceKit: 46 % of
    /// its vertices are not seen by a frontal camera) otherwise spends nearly half its
    /// samples on the back and sides of the head. -0.5 keeps the sides of the head (turns) and every
    /// vertex of a face-area rig (the built-in face); 0 measured no better on
    /// track_bench --real and cost the built-in face's pose (0.31 -> 0.34 mm).
    double sampleMinNormalZ = -0.5;
    int rigidSamples = 700;            ///< vertices used by ICP (of the rigid set when rigidIcpOnly, else of the fit samples)
    /// true: ICP uses only the rig's rigid vertices (all samples when it has < 50).
    /// false (default): ICP uses the fit samples in the current expression (last
    /// frame's weights), re-run after the weight fit (poseRefinements); the robust
    /// gate drops vertices whose expression changed. Rigid-only is ill-conditioned
    /// on rigs whose rigid set is a thin border (the built-in face) or tiny (ICT: 24).
    bool rigidIcpOnly = false;
    int poseRefinements = 1;           ///< extra (ICP at full resolution + weight fit) rounds per frame
    int fitIterations = 1;             ///< correspondence <-> NNLS rounds per pose estimate (jointIterations 0)
    /// > 0: after the ICP, this many rounds of correspondences + one joint
    /// Gauss-Newton step of pose and weights (pose eliminated by its Schur
    /// complement, NNLS on the weights); replaces poseRefinements / fitIterations.
    /// 0: alternate ICP (weights fixed) and NNLS (pose fixed) instead. 4 (was 3):
    /// projective correspondences follow lips and lids that slide along the skin only
    /// a little per round; on the co-activated performances of track_bench --real
    /// (exact rig, --sparsity 0, seeds 3 / 7 / 11) 3 -> 4 rounds with
    /// sampleMinNormalZ -0.5 took the mean vertex error 0.86 / 1.00 / 0.91 ->
    /// 0.80 / 0.79 / 0.84 mm for 1.11-1.15x the thread CPU time; 6 rounds reach
    /// 0.73-0.77 mm at 1.4x. The face-lab rows (track_bench --accuracy-only) hold.
    int jointIterations = 4;
    double upperBound = 1.0;           ///< alpha <= this (infinity = no upper bound)
    double smoothness = 0.1;           ///< lambda_t, mm^2 per unit weight^2: ||alpha - alpha_prev||^2
    /// lambda_r, mm^2: ||alpha||^2 (resolves near-duplicate shapes toward 0). It also
    /// shrinks every weakly seen shape: ICT eyeSquint moves the visible depth by 0.076 mm
    /// rms per unit weight that no rigid motion or other shape explains (0.0058 mm^2 of
    /// information, track_bench --real --shape-report), so 0.02 kept it at about a quarter
    /// of its truth. 0.02 -> 0.005 (with fitNormalRadiusPx 2) on track_bench --real
    /// (exact rig, --sparsity 0, seeds 3 / 7 / 11 / 19): weight MAE 0.072 / 0.075 / 0.072 /
    /// 0.077 -> 0.067 / 0.071 / 0.069 / 0.073; lower (0.0005) lets the depth noise through
    /// (0.101 at seed 7 before the wider normals). The face-lab rows (track_bench
    /// --accuracy-only) gain too.
    double regularization = 0.005;
    /// > 1: the point-to-plane rows of the weight fit use the depth normal over a
    /// (2r+1)^2 window (track_detail::windowNormal: 12 pixels at distance r) instead of
    /// the 1-pixel central difference (1 = that; the rigid ICP keeps it). Kinect-v1 depth
    /// noise (about 1.4 mm at 0.7 m) over a 2.6 mm baseline tilts the 1-pixel normal by
    /// tens of degrees, and a noisy normal in the Jacobian biases the weights of shapes
    /// that slide along the skin (lids, lips) toward 0 (errors in the regressors).
    /// Measured 1 -> 2 on track_bench --real (exact rig, --sparsity 0, seeds 3 / 7 / 11 /
    /// 19, regularization 0.02): mean vertex error 0.78 / 0.72 / 0.79 / 0.80 -> 0.65 / 0.61
    /// / 0.69 / 0.66 mm, worst frame 2.37 / 1.81 / 1.91 / 3.38 -> 1.46 / 1.02 / 1.24 / 1.15
    /// mm, weight MAE 0.078 / 0.080 / 0.077 / 0.082 -> 0.072 / 0.075 / 0.072 / 0.077; radius
    /// 3 or the 4-neighbour cross at 3 px measured about the same, 4 and more worse.
    int fitNormalRadiusPx = 2;
    /// > 0: the depth point of each point-to-plane row of the weight fit is the centroid of
    /// the valid pixels of the (2r+1)^2 window within fitDepthGateMm of the centre pixel's
    /// depth (track_detail::windowDepthPoint) instead of the one pixel (0 = that; the rigid
    /// ICP keeps the pixel). Kinect-v1 noise is independent from frame to frame but only
    /// 1500 samples read the depth, one pixel each: more samples helped (track_bench --real
    /// seed 7, no landmarks: 3000 / 6000 samples, weight MAE 0.072 -> 0.066 / 0.063 for x1.35
    /// / x2.05 the thread CPU; noise free no gain), so the pixels beside each sample carry
    /// information the fit threw away. A 3x3 window averages it in at about 2 % of the CPU;
    /// wider windows leave the tangent plane on curved skin (radius 2 / 3: 0.070 / 0.075
    /// against 0.068 for 1). Measured 0 -> 1 on track_bench --real-exact-only --sparsity 0
    /// (exact rig, seeds 7 / 3 / 11), depth only: weight MAE 0.072 / 0.067 / 0.070 -> 0.068 /
    /// 0.064 / 0.067, mean vertex error 0.60 / 0.62 / 0.66 -> 0.56 / 0.59 / 0.60 mm; with dlib
    /// landmarks at weight 0.005 (useDlibLandmarkTerm) see the README; the face-lab rows
    /// (--accuracy-only) built-in 0.0128 / 0.494 -> 0.0091 / 0.385, ICT 0.0143 / 0.452 ->
    /// 0.0114 / 0.394 (weight MAE / vertex mm).
    int fitDepthRadiusPx = 1;
    double fitDepthGateMm = 6.0;  ///< window pixels farther than this in depth from the centre are left out
    /// > 0: each point-to-plane row of the weight fit is weighted by the inverse variance
    /// of a Kinect-v1 noise model (Nguyen 2012: axial sigma growing with (z - 0.4)^2 and
    /// sharply at grazing incidence, plus disparity quantization; theta from the row's
    /// normal against the view ray, clamped to 80 deg), normalized to a mean of 1 so the
    /// priors keep their balance. 1 = the axial sigma, 2 = the axial sigma times
    /// cos(theta) (what a point-to-plane residual sees). 0 (default) = every row the same
    /// weight: neither mode helps. track_bench --real-exact-only --sparsity 0, seeds 7 / 11 /
    /// 3 / 19, exact rig, weight MAE 0.0713 / 0.0693 / 0.0669 / 0.0726 (vertex 0.60 / 0.66 /
    /// 0.62 / 0.64 mm); mode 1 0.0744 / 0.0732 / 0.0701 / 0.0743 (0.67 / 0.73 / 0.68 / 0.69 mm:
    /// it down-weights the grazing lid, lip and nose-side rows, whose residual noise is not
    /// larger, since the axial noise reaches the residual times cos theta); mode 2 0.0711 /
    /// 0.0693 / 0.0671 / 0.0727 (same vertex error; with dlib landmarks 0.0709 / 0.0732 /
    /// 0.0691 / 0.0733 against 0.0709 / 0.0744 / 0.0696 / 0.0733). The weight error left is
    /// mostly the ridge's shrinkage of poorly separated shapes (--shape-report), not noise.
    /// Face-lab rows (--accuracy-only), mode 2: built-in 0.0127 / 0.494 -> 0.0128 / 0.490,
    /// ICT 0.0145 / 0.453 -> 0.0135 / 0.441 (weight MAE / vertex mm); +4-8 % thread CPU
    /// (--speed-only).
    int fitNoiseWeighting = 0;
    /// > 0: point-to-plane residuals beyond this many mm count linearly (Huber, IRLS over
    /// the joint rounds), on top of the outlierSigmas gate. 0 = plain least squares (default):
    /// 1.5 mm measured 0.0713 / 0.0693 -> 0.0707 / 0.0689 weight MAE (seeds 7 / 11, as above).
    double fitHuberMm = 0.0;
    /// lambda_1, mm^2: an L1 prior on alpha (linear since alpha >= 0), reweighted
    /// per shape by the last frame's weight (sparsityReweight). The paper has none;
    /// depth alone cannot tell near-collinear shapes apart (built-in smile / grin:
    /// cosine 0.91, mostly tangential lip motion) and the ridge term splits the
    /// weight between them, while noise leaks into nearly invisible shapes (eye
    /// blinks) that alpha >= 0 cannot cancel. Measured weight MAE on 300-frame
    /// Kinect-noise performances with 5 moving shapes (track_bench --seed 7 / 11):
    /// none 0.052 / 0.059 (built-in), 0.039 / 0.041 (ICT); plain L1 0.01: 0.034 /
    /// 0.048, 0.023 / 0.022; reweighted 0.02 (default): 0.024 / 0.042, 0.019 /
    /// 0.016; vertex and pose errors unchanged. The price: when every shape moves
    /// at once (track_bench --pipeline, 8 of 8) it biases weights down, 0.077 ->
    /// 0.084 with the true rig (plain L1 0.01: 0.090).
    double sparsity = 0.02;
    /// > 0: shape i's L1 weight is at most sparsityCap * e_i, e_i = the diagonal of the
    /// point-to-plane Gram (mm^2 per unit weight^2, this frame): a weight threshold
    /// of at most sparsityCap. Without it the L1 switches off shapes that move few
    /// samples: ICT eyeWide (0.27 mm rms normal motion per unit) needs a weight
    /// above ~0.3 to overcome sparsity 0.02, mouthLowerDown (0.32 mm) the same.
    double sparsityCap = 0.0;
    double sparsityReweight = 0.1;     ///< > 0: shape i's L1 weight is sparsity * e / (e + alpha_prev_i), e = this (0 = plain L1)
    double landmarkWeight = 0.0;       ///< per landmark px^2 vs the mean point term (0 = ignore frame.landmarks)
    /// > 0: the landmark term subtracts a per-landmark pixel offset, the mean of
    /// (detected - rig landmark projected) after each tracked frame over this many
    /// frames (running, then exponential). A detector's points and a rig's landmark
    /// vertices rarely mean the same skin point: dlib on rendered ICT faces sits 3.6 px
    /// above the eye landmark vertices, 1.9 px above the brows (track_bench --real
    /// --rgb-landmarks), which pulled the lids open. Measured there (exact rig, --sparsity 0,
    /// landmark weight 0.05): 0 frames 0.98 mm mean vertex error, worst frame 1.83 mm;
    /// 30 frames 0.78 / 1.60 mm; 100 frames 0.80 / 1.61 mm. The price: the offset also
    /// absorbs the tracker's own early errors, so with exact landmarks (no definition
    /// offset; tests/track_landmarks_test.cpp) the moving shapes' weight error rises
    /// 0.096 -> 0.177. 0 (default) = raw detections; face-track run --landmarks dlib uses 30.
    int landmarkBiasFrames = 0;
    /// > 0: landmark residuals beyond this many pixels are down-weighted (Huber).
    /// dlib's lip points on some faces stray 6-7 px (track_bench --real --seed 11);
    /// measured there with weight 0.02 and a learned offset: 3 px takes the mean
    /// vertex error 1.22 -> 1.00 mm. face-track run --landmarks dlib uses 3.
    double landmarkHuberPx = 0.0;
    /// > 0: the mouth and eye openings' depth holes pull the rig's inner-lip and
    /// eyelid landmark vertices (needs 68 landmarkVertices) to the hole's far edge
    /// in their image column when they sit on the wrong side of it and the model's
    /// opening there is narrower than holeEdgeOpenRatio times the hole: a lip closed
    /// over an open mouth, a lid lowered over an open eye, which point-to-plane cannot
    /// see (samples in a hole have no correspondence and the closed lip slides along
    /// the skin). Per vertex, px^2 against the mean point term (mm^2); frames without
    /// holes are unchanged. Measured on track_bench --real (exact rig, --sparsity 0,
    /// seeds 3 / 7 / 11), 0 -> 0.1: mean vertex error 0.80 / 0.79 / 0.84 -> 0.78 /
    /// 0.72 / 0.79 mm, worst frame 2.66 / 3.33 / 2.28 -> 2.37 / 1.81 / 1.91 mm (seed 7
    /// frames 13-44: lips closed over a wide-open mouth). Without the ratio test
    /// (every opening matched to its hole) slightly open mouths over-open (seed 11
    /// worst frame 3.5 mm): the hole edge is not quite the rim vertex.
    double holeEdgeWeight = 0.1;
    double holeEdgeOpenRatio = 1.0;    ///< fire only where the model's opening < this * the hole's (0 = always)
    int holeEdgeGapPx = 6;             ///< at most this many valid pixels between a rim vertex and the hole
    /// Off while the face turns more than this from the camera (its +z against the
    /// view ray): occlusion holes beside the nose and past the cheek then lie next to
    /// the lids and lips (track_bench --accuracy-only's 30 deg fast turn, built-in face:
    /// pose max 0.93 -> 1.63 mm without this test).
    double holeEdgeMaxTurnDeg = 20.0;
    /// > 0: the eye openings' depth holes measure the lids, column by column. A rig whose
    /// mesh has an opening at each eye (a boundary loop near the eye's 68-landmark
    /// centroid; ICT-FaceKit) predicts where the sensor sees no surface: in each image column
    /// between the eye's corners (less lidContourMarginFrac of the width at each end) the
    /// lowest projected point of the upper lid's band (the vertices within lidContourRings
    /// edges of the opening, interpolated between the best one on each side of the column)
    /// and the highest of the lower lid's. Where the frame has a hole in that column within
    /// holeEdgeGapPx of the model's opening, bounded by skin near the model's depth, the
    /// middle of the model's opening is pulled to the middle of the hole (lidContourEdges
    /// false, default) or each lid to its edge (true); rows px, per column, px^2 against the
    /// mean point term, mm^2. The lids' motion is mostly along the skin (eyeSquint raises the
    /// lower lid about 2 mm, 1.5 px at 0.7 m, but moves the visible depth by 0.08 mm rms that
    /// no rigid motion or other shape explains), so point-to-plane rows barely see it. No rows
    /// where the frame shows no hole (a closed eye, or a sensor that measures the eyeball),
    /// nor while the face turns more than holeEdgeMaxTurnDeg.
    /// Why the middle: a Kinect-like sensor loses pixels next to depth edges, so its hole is
    /// wider than the lids' silhouettes (the face lab's noise, KinectNoiseOptions
    /// silhouetteBandPx 1 at 0.6: at the tracked weights the hole's top edge lies 0.4-1.2 px
    /// above the upper lid, its bottom 0.3-1.0 px below the lower), and the two
    /// edges' rows read that widening as open lids (track_bench --accuracy-only, ICT: weight
    /// MAE 0.0109 -> 0.0241 at 0.005 with lidContourEdges). The middle of the hole moves with
    /// the lids and not with a widening on both sides: ICT 0.0109 / 0.242 mm -> 0.0093 /
    /// 0.207 mm at 0.02. track_bench --real-exact-only --sparsity 0 (exact rig, depth only,
    /// seeds 7 / 3 / 11 / 5 / 13): 0.069 / 0.064 / 0.066 / 0.066 / 0.069 -> 0.067 / 0.062 /
    /// 0.064 / 0.065 / 0.068 (README: with landmarks, and the figures' noise); with
    /// lidContourEdges (that sequence's sensor keeps the pixels beside the eye holes) 0.065 /
    /// 0.060 / 0.063 at 0.01 in every round. About 0.03 ms per frame (20 shapes, thread CPU).
    double lidContourWeight = 0.02;
    /// false: each column's one row is the opening's midline, (upper + lower) / 2 against the
    /// middle of the hole, which an edge dropout that widens the hole on both sides leaves in
    /// place; true: a row per lid, at the hole's two edges.
    bool lidContourEdges = false;
    int lidContourRings = 4;            ///< band of the lids: vertices within this many edges of the opening
    double lidContourMarginFrac = 0.2;  ///< columns left out at each eye corner, fraction of the eye's width
    int lidContourColumnStep = 1;       ///< every this-many-th image column between the corners
    /// > 0: only in the last this-many rounds of the weight fit (0 = every round). Each round
    /// solves the whole problem again, so the last round's rows shape the frame's result;
    /// 1 (default) costs about a quarter of every round's (track_bench --real seed 7, 57
    /// shapes: every round weight MAE 0.066 at x1.15-1.23 the thread CPU, the last round 0.066
    /// at x1.01).
    int lidContourRounds = 1;
    int holeEdgeMinPx = 1;             ///< a shorter hole (sensor dropout) is no opening
    int holeEdgeMaxPx = 40;            ///< a longer hole (the background past the chin) is no opening
    double maxCorrespondenceDistance = 0.01;  ///< m, point-to-point gate for the weight fit
    double outlierSigmas = 3.0;        ///< weight-fit residual gate in robust sigmas (floor 1.5 mm)
    bool predictMotion = true;         ///< constant-velocity prediction of the ICP start
    int roiMarginPx = 24;              ///< margin around the projected face for the work region
    int minValidPixels = 1500;         ///< fewer valid pixels in the face region = flagged
    double maxIcpRmse = 0.004;         ///< m; larger = diverged
    double minInlierFraction = 0.3;    ///< of the rigid samples; fewer = diverged
    double maxPoseJump = 0.05;         ///< m per frame of the head (sample centroid) beyond the prediction = diverged
    double maxPoseJumpDeg = 20.0;      ///< degrees per frame beyond the prediction = diverged
    /// Orientation used to (re-)initialize: rig frame (x left of the subject, y up,
    /// z out of the face) -> camera (x right, y down, z forward) = 180 deg about x.
    Eigen::Matrix3d initialRotation = Eigen::Vector3d(1, -1, -1).asDiagonal();
    double metresPerUnit = 0.0;        ///< 0 = from rig.neutral.units
    bool reconstruct = true;           ///< fill TrackResult::vertices (E, rig units, rig frame)
};

/// Per-stage wall times of one frame, milliseconds.
struct TrackTimings {
    double smoothing = 0, icp = 0, correspondences = 0, nnls = 0, reconstruction = 0, total = 0;
};

/// What track() returns for one frame.
struct TrackResult {
    Eigen::VectorXd weights;      ///< alpha, rig.numShapes()
    Pose pose = Pose::Identity(); ///< filtered head pose: x_camera = pose * (metresPerUnit * x_rig)
    Pose rawPose = Pose::Identity(); ///< unfiltered ICP pose
    unsigned status = kTrackOk;   ///< TrackStatus bits
    bool tracked = false;         ///< weights and pose come from this frame (status has no failure bit)
    TrackTimings timings;
    ProjectiveIcpResult icp;      ///< the rigid stage's diagnostics
    double fitRmse = 0.0;         ///< m, point-to-plane residual of the weight fit (inliers)
    int fitCorrespondences = 0;
    int nnlsSolves = 0;
    int fitRounds = 0;            ///< correspondence + solve rounds of the weight fit this frame
    int holeEdges = 0;            ///< rim vertices pulled to a hole edge in the last round (holeEdgeWeight)
    int lidColumns = 0;           ///< image columns whose eye hole measured the lids in the last round (lidContourWeight)
    Eigen::MatrixX3d vertices;    ///< E = N + sum alpha_i B_i (rig units, rig frame) when options.reconstruct
    std::string report() const;   ///< one line
};

/// Built once from a rig (precomputes samples and a packed delta matrix), then
/// fed frames in order.
///
/// Threading: a Tracker holds one stream's state (temporal depth filter, last
/// pose, weights, pose filter), so use one Tracker per stream and call track() /
/// reset() from one thread at a time; several Trackers may run in parallel
/// threads. The Rig is copied at construction: one (const) Rig may be shared by
/// any number of Trackers and threads, and changing it later does not affect them.
/// A Frame is only read. Corrupt or dropped frames (zero, NaN, Inf or random
/// depth; empty depth) are flagged and held, and tracking resumes with the next
/// good frame (re-initializing from a face crop when needed).
class Tracker {
public:
    /// Throws InvalidInputError for an invalid rig, unknown units (and
    /// metresPerUnit 0) or bad options.
    explicit Tracker(const Rig& rig, const TrackerOptions& options = {});
    ~Tracker();
    Tracker(const Tracker&) = delete;
    Tracker& operator=(const Tracker&) = delete;

    /// Tracks one frame; never throws for a bad frame (flags it and holds the last
    /// good state instead). Before the first good frame weights are 0.
    TrackResult track(const Frame& frame);
    /// Forgets all temporal state: the next frame re-initializes.
    void reset();
    const Rig& rig() const;
    const TrackerOptions& options() const;
    double metresPerUnit() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace wrinkle
