// Private to the tracker (tracker.cpp, weight_fit.cpp, sample_set.cpp, hole_edge.cpp, window_normal.cpp): the
// sampled rig vertices and the per-stream state behind Tracker's pimpl.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "capture/detail_depth_normal.hpp"
#include "wrinkle/track/tracker.hpp"

namespace wrinkle {
namespace track_detail {

using Clock = std::chrono::steady_clock;
inline double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Vertices sampled for a stage: neutral positions (metres), normals, packed deltas (metres per unit weight).
struct SampleSet {
    std::vector<int> index;
    Eigen::VectorXf neutral;  // 3S
    RowMatrixXf deltas;       // 3S x n
    std::vector<Eigen::Vector3f> normals;
    std::vector<Eigen::Vector3f> positions;  // current expression: the weights of the last update()

    void build(const Rig& rig, const Eigen::MatrixX3d& normalsAll, std::vector<int> idx, double s);
    /// positions = neutral + deltas alpha; nothing to do when alpha equals the last call's (exactly).
    void update(const Eigen::VectorXd& alpha);

private:
    Eigen::VectorXd lastAlpha;  // the weights positions hold (haveAlpha)
    bool haveAlpha = false;

public:
};

/// The rig's landmark vertices (Rig::landmarkVertices) packed for the per-round landmark and
/// hole-edge terms: each landmark's neutral position and the deltas of the shapes that move it
/// (rig units), side by side, so that evaluating them does not walk n separate V x 3 delta
/// matrices (57 ICT shapes: about 170 cache misses per landmark, every round).
struct LandmarkSet {
    Eigen::Matrix3Xd neutral;                  // 3 x L
    std::vector<std::vector<int>> shapes;      // per landmark: the shapes with a nonzero delta there, ascending
    std::vector<Eigen::Matrix3Xd> deltas;      // per landmark: 3 x shapes[l].size()

    void build(const Rig& rig);
    /// The same for any of the rig's vertices (in this order).
    void build(const Rig& rig, const std::vector<int>& vertices);
    int size() const { return static_cast<int>(shapes.size()); }
    /// Landmark l in the expression alpha (rig units): N + sum alpha_i B_i, in ascending i.
    Eigen::Vector3d position(int l, const Eigen::VectorXd& alpha) const {
        Eigen::Vector3d x = neutral.col(l);
        const std::vector<int>& sh = shapes[l];
        for (size_t k = 0; k < sh.size(); ++k)
            if (alpha[sh[k]] != 0) x += alpha[sh[k]] * deltas[l].col(static_cast<Eigen::Index>(k));
        return x;
    }
};

/// The nonzero stretches of each column of a dense matrix (the rig's 3V x n deltas: a
/// blendshape moves one region, 57 ICT shapes leave most of the face at exact zero), for
/// E = N + sum alpha_i B_i over the stretches only. The skipped entries would add exact zeros,
/// so the sums are the dense ones, bit for bit.
struct ColumnRuns {
    /// Per column: [begin, end) pairs, ascending; runs closer than `gap` zeros are merged.
    std::vector<std::vector<std::pair<int, int>>> runs;

    void build(const Eigen::MatrixXf& m, int gap = 16);
    /// e += a * m.col(i) on column i's runs (a product, then a sum, each rounded: AVX2 eight at a
    /// time where the CPU has it, else SSE2; the same bits either way).
    void axpy(int i, float a, const Eigen::MatrixXf& m, Eigen::VectorXf& e) const;
};

/// `count` of `all` at random (sorted), or all of them when there are no more.
std::vector<int> subsample(std::vector<int> all, int count, unsigned seed);

/// A rig landmark on the rim of the mouth or an eye (hole_edge.cpp): iBUG index and
/// its skin side in the image (+1 = down: lower lip and lids, -1 = up).
struct HoleRimVertex {
    int landmark;
    int skin;
    int partner;  ///< the landmark across the opening (upper <-> lower)
};
/// The inner-lip and eyelid landmarks of the iBUG 68 layout.
const std::vector<HoleRimVertex>& holeRimLandmarks();
/// The image row (pixel edge, row units) of the far edge of a depth hole met by
/// scanning column round(u) of `depth` from row round(v) in direction `skin`: at
/// most gapPx valid pixels before the hole, at most maxPx hole pixels (their count in
/// *holeLength), and the
/// first valid pixel after it within maxDepthStep (m) of z. NaN when there is none.
double holeEdgeTarget(const cv::Mat& depth, double u, double v, int skin, double z, int gapPx, int maxPx,
                      double maxDepthStep, int* holeLength = nullptr);

/// One eye opening of the rig's mesh for the lid-contour term (lid_contour.cpp): the
/// vertices within lidContourRings edges of the opening's boundary loop, split into the
/// upper and the lower lid by the line through the eye's corner landmarks (rig frame), and
/// the mesh's triangles whose three vertices lie in one of them.
struct LidContour {
    LandmarkSet upper, lower;  // packed band vertices
    std::vector<Eigen::Vector3i> upperTriangles, lowerTriangles;  // the mesh's triangles within a band (its indices)
    std::vector<Eigen::Vector2i> upperEdges, lowerEdges;  // those triangles' edges, each once (a < b)
    Eigen::VectorXf upperNeutral, lowerNeutral;  // 3K: the bands' neutral positions (rig units), x y z per vertex
    Eigen::MatrixXf upperDeltas, lowerDeltas;    // 3K x m: their deltas, for the positions in one product
    std::vector<int> upperShapes, lowerShapes;   // the m shapes that move each band (the deltas' columns)
    int cornerA = -1, cornerB = -1;  // the corner landmarks (iBUG index): the columns between them
};
/// The rig's eye openings: for each eye of the iBUG 68 landmarks (36-41, 42-47) the mesh
/// boundary loop nearest the eye's landmark centroid, when it lies within half the eye's
/// width of it. Empty when the rig has no 68 landmarks or its mesh no such openings.
std::vector<LidContour> buildLidContours(const Rig& rig, int rings);
/// The data's opening in image column x between rows y0 and y1 (inclusive): the longest run
/// of hole pixels there that ends inside the window on both sides on valid pixels within
/// maxDepthStep (m) of z. False when none; else the run's first and last rows.
bool lidHoleRun(const cv::Mat& depth, int x, int y0, int y1, double z, double maxDepthStep, int& first, int& last);

/// The depth normal at pixel (u, v) from the 12 pixels at distance `radius` on the
/// rows v - radius, v, v + radius and the columns u - radius, u, u + radius (a Sobel-like
/// estimate over the (2 radius + 1)^2 window, window_normal.cpp), toward the camera. False
/// when (u, v) or any of them is invalid, outside the image, or farther than
/// radius * jump (m) in depth from (u, v): the caller keeps its 1-pixel normal there.
bool windowNormal(const cv::Mat& depth, const Intrinsics& k, int u, int v, int radius, float jump, Eigen::Vector3f& n);
/// The same with the float intrinsics made once by the caller (the weight fit's loop over
/// its samples: the same bits, without two divisions per call).
bool windowNormal(const cv::Mat& depth, const detail::FastIntrinsics& fk, int u, int v, int radius, float jump,
                  Eigen::Vector3f& n);

/// The centroid of the back-projected valid pixels of the (2 radius + 1)^2 window around
/// (u, v) whose depth is within `gate` (m) of (u, v)'s (window_normal.cpp): a depth point
/// with the sensor's pixel noise averaged, on the surface's tangent plane up to the
/// curvature times the window's spread (a plane's points average onto the plane). False
/// when radius < 1 or (u, v) is outside the image or invalid; q is then unchanged.
bool windowDepthPoint(const cv::Mat& depth, const Intrinsics& k, int u, int v, int radius, float gate, Eigen::Vector3f& q);
/// The same with the caller's float intrinsics (see windowNormal).
bool windowDepthPoint(const cv::Mat& depth, const detail::FastIntrinsics& fk, int u, int v, int radius, float gate,
                      Eigen::Vector3f& q);

}  // namespace track_detail

struct Tracker::Impl {
    using SampleSet = track_detail::SampleSet;
    Rig rig;
    TrackerOptions opt;
    double s = 0.001;  // metres per rig unit
    int n = 0;
    SampleSet fit, rigid;
    track_detail::LandmarkSet landmarks;  // the rig's landmark vertices (landmark and hole-edge terms)
    std::vector<track_detail::LidContour> lids;  // the rig's eye openings (lidContourWeight)
    Eigen::VectorXf fullNeutral;  // 3V, rig units
    Eigen::MatrixXf fullDeltas;   // 3V x n, rig units
    track_detail::ColumnRuns fullDeltaRuns;  // fullDeltas' nonzero stretches (the reconstruction)
    Eigen::VectorXf recon;        // 3V: the reconstruction's float sums (kept: no allocation per frame)
    track_detail::RowMatrixXf fitJ;  // S x (P + n): the weight fit's rows (kept: no allocation per call)
    Eigen::VectorXf fitR0;           // S: their residuals
    // State.
    TemporalDepthFilter smoother;
    PoseFilter poseFilter;
    Intrinsics K;
    bool haveK = false, tracking = false, haveVelocity = false;
    Pose lastRaw = Pose::Identity(), prevRaw = Pose::Identity(), lastPose = Pose::Identity();
    Eigen::VectorXd alpha;
    Eigen::VectorXd alphaFrame;  // weights at the start of the frame (temporal term)
    std::vector<Eigen::Vector2d> landmarkBias;  // px: detector minus rig landmark, per landmark (landmarkBiasFrames)
    int landmarkBiasCount = 0;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // centroid of the neutral's fit samples, metres, rig frame

    Impl(const Rig& r, const TrackerOptions& o) : rig(r), opt(o), smoother(o.smoothing), poseFilter(o.poseFilter) {}

    /// The face's projected bounding box (+ margin) at `pose`, or empty.
    cv::Rect projectedBox(const Pose& pose, const Intrinsics& k);
    static Intrinsics cropped(const Intrinsics& k, const cv::Rect& roi);
    /// Weight fit (and joint pose step when solvePose), weight_fit.cpp.
    void fitWeights(const cv::Mat& depth, const Intrinsics& k, Pose& pose, const Frame& frame, const cv::Rect& roi,
                    TrackResult& r, int iterations, bool solvePose);
    /// 2D landmark rows added to the normal equations, weight_fit.cpp.
    void addLandmarks(const Frame& frame, const Pose& pose, const cv::Rect& roi, int P, Eigen::MatrixXd& G,
                      Eigen::VectorXd& h);
    /// Hole-edge rows (holeEdgeWeight) added to the normal equations, hole_edge.cpp.
    /// `depth` is the work region and `k` its intrinsics.
    void addHoleEdges(const cv::Mat& depth, const Intrinsics& k, const Pose& pose, int P, Eigen::MatrixXd& G,
                      Eigen::VectorXd& h, TrackResult& r);
    /// Lid-contour rows (lidContourWeight) added to the normal equations, lid_contour.cpp.
    void addLidContours(const cv::Mat& depth, const Intrinsics& k, const Pose& pose, int P, Eigen::MatrixXd& G,
                        Eigen::VectorXd& h, TrackResult& r);
    /// After a tracked frame: the running per-landmark offset, weight_fit.cpp.
    void updateLandmarkBias(const Frame& frame, const Pose& pose);
    /// Face crop + ICP from the initial orientation.
    bool initialize(const cv::Mat& depth, TrackResult& r, Pose& pose, cv::Rect& roi);
};

}  // namespace wrinkle
