// The per-frame tracker (paper 4.1): smoothing -> rigid ICP -> pose filter -> NNLS weights -> E.
#include "wrinkle/track/tracker.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "detail/projective_match.hpp"
#include "wrinkle/capture/depth_points.hpp"
#include "wrinkle/capture/face_crop.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/track/nnls.hpp"

namespace wrinkle {

std::string trackStatusString(unsigned s) {
    if (s == kTrackOk) return "ok";
    std::string out;
    auto add = [&](unsigned bit, const char* name) {
        if (s & bit) out += (out.empty() ? "" : "+") + std::string(name);
    };
    add(kTrackInitialized, "init");
    add(kTrackNoDepth, "no-depth");
    add(kTrackNoFace, "no-face");
    add(kTrackTooFewPixels, "few-pixels");
    add(kTrackIcpDiverged, "icp-diverged");
    add(kTrackHeld, "held");
    return out;
}

std::string TrackResult::report() const {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(2);
    os << trackStatusString(status) << ": icp rmse " << icp.rmse * 1000 << " mm (" << icp.iterations
       << " it), fit rmse " << fitRmse * 1000 << " mm on " << fitCorrespondences << ", " << timings.total << " ms";
    return os.str();
}

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Vertices sampled for a stage: neutral positions (metres), normals, packed deltas (metres per unit weight).
struct SampleSet {
    std::vector<int> index;
    Eigen::VectorXf neutral;  // 3S
    RowMatrixXf deltas;       // 3S x n
    std::vector<Eigen::Vector3f> normals;
    std::vector<Eigen::Vector3f> positions;  // scratch: current expression

    void build(const Rig& rig, const Eigen::MatrixX3d& normalsAll, std::vector<int> idx, double s) {
        index = std::move(idx);
        const int S = static_cast<int>(index.size()), n = rig.numShapes();
        neutral.resize(3 * S);
        deltas.resize(3 * S, n);
        normals.resize(S);
        positions.resize(S);
        for (int j = 0; j < S; ++j) {
            const int v = index[j];
            for (int c = 0; c < 3; ++c) {
                neutral[3 * j + c] = static_cast<float>(s * rig.neutral.vertices(v, c));
                for (int i = 0; i < n; ++i) deltas(3 * j + c, i) = static_cast<float>(s * rig.deltas[i](v, c));
            }
            normals[j] = normalsAll.row(v).transpose().cast<float>();
        }
    }
    void update(const Eigen::VectorXd& alpha) {
        Eigen::VectorXf p = neutral;
        if (alpha.size() > 0) p.noalias() += deltas * alpha.cast<float>();
        for (size_t j = 0; j < positions.size(); ++j) positions[j] = p.segment<3>(3 * j);
    }
};

std::vector<int> subsample(std::vector<int> all, int count, unsigned seed) {
    if (count <= 0 || static_cast<int>(all.size()) <= count) return all;
    std::mt19937 rng(seed);
    std::shuffle(all.begin(), all.end(), rng);
    all.resize(count);
    std::sort(all.begin(), all.end());
    return all;
}

}  // namespace

struct Tracker::Impl {
    Rig rig;
    TrackerOptions opt;
    double s = 0.001;  // metres per rig unit
    int n = 0;
    SampleSet fit, rigid;
    Eigen::VectorXf fullNeutral;  // 3V, rig units
    Eigen::MatrixXf fullDeltas;   // 3V x n, rig units
    // State.
    TemporalDepthFilter smoother;
    PoseFilter poseFilter;
    Intrinsics K;
    bool haveK = false, tracking = false, haveVelocity = false;
    Pose lastRaw = Pose::Identity(), prevRaw = Pose::Identity(), lastPose = Pose::Identity();
    Eigen::VectorXd alpha;
    Eigen::VectorXd alphaFrame;  // weights at the start of the frame (temporal term)
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // centroid of the neutral's fit samples, metres, rig frame

    Impl(const Rig& r, const TrackerOptions& o) : rig(r), opt(o), smoother(o.smoothing), poseFilter(o.poseFilter) {}

    cv::Rect projectedBox(const Pose& pose, const Intrinsics& k) {
        fit.update(alpha);
        const Eigen::Matrix3f R = pose.linear().cast<float>();
        const Eigen::Vector3f t = pose.translation().cast<float>();
        float u0 = 1e9f, v0 = 1e9f, u1 = -1e9f, v1 = -1e9f;
        int inFront = 0;
        for (const auto& q : fit.positions) {
            const Eigen::Vector3f p = R * q + t;
            if (!(p.z() > 0.05f)) continue;
            ++inFront;
            const float u = static_cast<float>(k.fx * p.x() / p.z() + k.cx), v = static_cast<float>(k.fy * p.y() / p.z() + k.cy);
            u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
        }
        if (inFront == 0) return {};
        const int m = opt.roiMarginPx;
        const int x0 = (std::max(0, static_cast<int>(u0) - m)) & ~1, y0 = (std::max(0, static_cast<int>(v0) - m)) & ~1;
        const int x1 = std::min(k.width, static_cast<int>(u1) + m + 1), y1 = std::min(k.height, static_cast<int>(v1) + m + 1);
        if (x1 - x0 < 16 || y1 - y0 < 16) return {};
        return {x0, y0, x1 - x0, y1 - y0};
    }

    static Intrinsics cropped(const Intrinsics& k, const cv::Rect& roi) {
        Intrinsics c = k;
        c.cx -= roi.x;
        c.cy -= roi.y;
        c.width = roi.width;
        c.height = roi.height;
        return c;
    }

    // Weight fit by NNLS on projective point-to-plane correspondences (+ landmarks),
    // jointly with a pose update when `solvePose` (then `pose` is refined in place).
    //
    // Joint solve: one Gauss-Newton step of min ||J_a (alpha - alpha0) + J_p xi + r0||^2
    // (+ landmarks, temporal and ridge terms) over the 6 pose increments xi
    // (rotation vector, translation, camera frame) and the weights. The pose block
    // is eliminated by its Schur complement, NNLS solves the reduced n x n problem
    // with the bounds, and xi follows by back substitution. Measured on the
    // built-in face (whose jaw / mouth sideways shapes are 91 % explained by a
    // rigid motion, track_bench --diagnose): alternating ICP (weights fixed) and
    // NNLS (pose fixed) stalls along these coupled directions, 0.57 deg mean
    // rotation error even without noise; the joint step does not.
    void fitWeights(const cv::Mat& depth, const Intrinsics& k, Pose& pose, const Frame& frame, const cv::Rect& roi,
                    TrackResult& r, int iterations, bool solvePose) {
        const Eigen::VectorXd& prev = alphaFrame;
        const detail::FastIntrinsics fk(k);
        const float gate2 = static_cast<float>(opt.maxCorrespondenceDistance * opt.maxCorrespondenceDistance);
        const int S = static_cast<int>(fit.index.size());
        const int P = solvePose ? 6 : 0, D = P + n;
        RowMatrixXf J(S, D);  // [pose | weights], mm per (rad, m | unit weight)
        Eigen::VectorXf r0(S);
        std::vector<float> absr;
        NnlsOptions no;
        no.upperBound = opt.upperBound;
        for (int it = 0; it < iterations; ++it) {
            auto t0 = Clock::now();
            const Eigen::Matrix3f R = pose.linear().cast<float>();
            const Eigen::Matrix3f Rt = R.transpose();
            const Eigen::Vector3f t = pose.translation().cast<float>();
            fit.update(alpha);
            int C = 0;
            for (int j = 0; j < S; ++j) {
                const Eigen::Vector3f p = R * fit.positions[j] + t;
                Eigen::Vector3f q, m;
                if (!detail::projectiveMatch(depth, fk, p, gate2, 0.02f, q, m)) continue;
                if ((R * fit.normals[j]).dot(m) < 0.5f) continue;
                const Eigen::Vector3f mr = Rt * m * 1000.0f;  // mm per metre of model displacement
                if (P) {
                    J.row(C).head<3>() = 1000.0f * p.cross(m).transpose();
                    J.row(C).segment<3>(3) = 1000.0f * m.transpose();
                }
                J.row(C).tail(n) = mr.x() * fit.deltas.row(3 * j) + mr.y() * fit.deltas.row(3 * j + 1) +
                                   mr.z() * fit.deltas.row(3 * j + 2);
                r0[C] = 1000.0f * m.dot(p - q);
                ++C;
            }
            // Robust gate on the residuals (MAD), floor 1.5 mm.
            float thr = 1e9f;
            if (C >= 8 && opt.outlierSigmas > 0) {
                absr.assign(C, 0);
                for (int c = 0; c < C; ++c) absr[c] = std::abs(r0[c]);
                std::nth_element(absr.begin(), absr.begin() + C / 2, absr.end());
                thr = std::max(1.5f, static_cast<float>(opt.outlierSigmas * 1.4826) * absr[C / 2]);
            }
            int kept = 0;
            double sse = 0;
            for (int c = 0; c < C; ++c) {
                if (std::abs(r0[c]) > thr) continue;
                if (kept != c) J.row(kept) = J.row(c), r0[kept] = r0[c];
                sse += static_cast<double>(r0[kept]) * r0[kept];
                ++kept;
            }
            r.fitCorrespondences = kept;
            r.fitRmse = kept > 0 ? std::sqrt(sse / kept) / 1000.0 : 0.0;
            if (kept < D + 10) {
                r.timings.correspondences += msSince(t0);
                break;
            }
            // Normal equations of [xi; alpha] with right side J^T (J_a alpha0 - r0).
            const auto Jk = J.topRows(kept);
            Eigen::VectorXf x0 = Eigen::VectorXf::Zero(D);
            x0.tail(n) = alpha.cast<float>();
            Eigen::MatrixXf Gf = Eigen::MatrixXf::Zero(D, D);
            Gf.selfadjointView<Eigen::Lower>().rankUpdate(Jk.transpose());
            Eigen::MatrixXd G = Gf.selfadjointView<Eigen::Lower>().toDenseMatrix().cast<double>() / kept;
            Eigen::VectorXd h = (Jk.transpose() * (Jk * x0 - r0.head(kept))).cast<double>() / kept;
            if (opt.landmarkWeight > 0 && !frame.landmarks.empty() &&
                frame.landmarks.size() == rig.landmarkVertices.size())
                addLandmarks(frame, pose, roi, P, G, h);
            r.timings.correspondences += msSince(t0);
            t0 = Clock::now();
            G.bottomRightCorner(n, n).diagonal().array() += opt.smoothness + opt.regularization;
            h.tail(n) += opt.smoothness * prev;
            // L1 on alpha >= 0 is linear: lambda_1 * sum(alpha). Reweighted (Candes, Wakin,
            // Boyd 2008) by the last frame's weight, so shapes in use are biased less.
            if (opt.sparsity > 0) {
                const double eps = opt.sparsityReweight;
                for (int i = 0; i < n; ++i)
                    h[P + i] -= eps > 0 ? opt.sparsity * eps / (eps + std::max(0.0, prev[i])) : opt.sparsity;
            }
            Eigen::MatrixXd Gr = G.bottomRightCorner(n, n);
            Eigen::VectorXd hr = h.tail(n);
            Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt;
            if (P) {
                Eigen::Matrix<double, 6, 6> Gpp = G.topLeftCorner<6, 6>();
                Gpp.diagonal().array() += 1e-9 * std::max(1.0, Gpp.diagonal().maxCoeff());
                ldlt.compute(Gpp);
                const Eigen::Matrix<double, 6, Eigen::Dynamic> X = ldlt.solve(G.topRightCorner(6, n));
                Gr.noalias() -= G.bottomLeftCorner(n, 6) * X;
                Gr = 0.5 * (Gr + Gr.transpose()).eval();
                hr.noalias() -= X.transpose() * h.head<6>();
            }
            const NnlsResult sol = solveNnlsGram(Gr, hr, no, alpha);
            r.nnlsSolves += sol.iterations;
            if (sol.x.allFinite()) alpha = sol.x;
            if (P) {
                const Eigen::Matrix<double, 6, 1> xi =
                    ldlt.solve(Eigen::Matrix<double, 6, 1>(h.head<6>() - G.topRightCorner(6, n) * alpha));
                const double angle = xi.head<3>().norm();
                // A step larger than any plausible correction is a bad linearization: keep the pose.
                if (xi.allFinite() && angle < 5.0 * M_PI / 180.0 && xi.tail<3>().norm() < 0.02) {
                    Pose delta = Pose::Identity();
                    if (angle > 0) delta.linear() = Eigen::AngleAxisd(angle, xi.head<3>() / angle).toRotationMatrix();
                    delta.translation() = xi.tail<3>();
                    pose = delta * pose;
                }
            }
            r.timings.nnls += msSince(t0);
        }
    }

    // 2D landmark term, linearized at the current weights: pixels, full-image coordinates.
    // With P = 6 the first 6 columns are the pose increments (rotation vector,
    // translation) of the joint solve.
    void addLandmarks(const Frame& frame, const Pose& pose, const cv::Rect&, int P, Eigen::MatrixXd& G,
                      Eigen::VectorXd& h) {
        const Intrinsics& k = frame.intrinsics;
        const Eigen::Matrix3d R = pose.linear();
        const int L = static_cast<int>(rig.landmarkVertices.size());
        Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * L, P + n);
        Eigen::VectorXd b(2 * L);
        int rows = 0;
        for (int l = 0; l < L; ++l) {
            const Eigen::Vector2d& obs = frame.landmarks[l];
            if (!obs.allFinite()) continue;
            const int v = rig.landmarkVertices[l];
            Eigen::Vector3d x = rig.neutral.vertices.row(v).transpose();
            for (int i = 0; i < n; ++i) x += alpha[i] * rig.deltas[i].row(v).transpose();
            const Eigen::Vector3d p = pose * (s * x);
            if (!(p.z() > 0)) continue;
            Eigen::Matrix<double, 2, 3> Jp;
            Jp << k.fx / p.z(), 0, -k.fx * p.x() / (p.z() * p.z()), 0, k.fy / p.z(), -k.fy * p.y() / (p.z() * p.z());
            Eigen::Matrix<double, 3, Eigen::Dynamic> Bv(3, n);
            for (int i = 0; i < n; ++i) Bv.col(i) = s * (R * rig.deltas[i].row(v).transpose());
            const Eigen::Matrix<double, 2, Eigen::Dynamic> Jl = Jp * Bv;
            const Eigen::Vector2d res = k.project(p) - obs;
            A.block(rows, P, 2, n) = Jl;
            if (P) {  // p + w x p + v: d p / d w = -[p]x, d p / d v = I
                Eigen::Matrix3d px;
                px << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
                A.block<2, 3>(rows, 0) = -Jp * px;
                A.block<2, 3>(rows, 3) = Jp;
            }
            b.segment(rows, 2) = Jl * alpha - res;
            rows += 2;
        }
        if (rows == 0) return;
        const double w = opt.landmarkWeight / (rows / 2);
        G += w * A.topRows(rows).transpose() * A.topRows(rows);
        h += w * A.topRows(rows).transpose() * b.head(rows);
    }

    bool initialize(const cv::Mat& depth, TrackResult& r, Pose& pose, cv::Rect& roi) {
        const FaceCropResult crop = cropFace(depth, K);
        if (!crop.found) {
            r.status |= kTrackNoFace;
            return false;
        }
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        int cnt = 0;
        for (int v = crop.box.y; v < crop.box.y + crop.box.height; v += 2)
            for (int u = crop.box.x; u < crop.box.x + crop.box.width; u += 2)
                if (crop.mask.at<unsigned char>(v, u)) c += K.unproject(u, v, depth.at<float>(v, u)), ++cnt;
        c /= std::max(1, cnt);
        fit.update(alpha);
        Eigen::Vector3d m = Eigen::Vector3d::Zero();
        for (const auto& p : fit.positions) m += opt.initialRotation * p.cast<double>();
        m /= std::max<size_t>(1, fit.positions.size());
        Pose p0 = Pose::Identity();
        p0.linear() = opt.initialRotation;
        p0.translation() = c - m;
        const int mg = opt.roiMarginPx * 2;
        roi = cv::Rect(crop.box.x - mg, crop.box.y - mg, crop.box.width + 2 * mg, crop.box.height + 2 * mg) &
              cv::Rect(0, 0, K.width, K.height);
        const DepthPyramid pyr(depth(roi), cropped(K, roi), std::max(opt.initIcp.levels, 1));
        r.icp = projectiveIcp(fit.positions, fit.normals, pyr, p0, opt.initIcp);
        if (r.icp.rmse > opt.maxIcpRmse || r.icp.correspondences < opt.minInlierFraction * fit.index.size()) {
            r.status |= kTrackIcpDiverged;
            return false;
        }
        pose = r.icp.pose;
        r.status |= kTrackInitialized;
        return true;
    }
};

Tracker::Tracker(const Rig& rig, const TrackerOptions& o) : impl_(std::make_unique<Impl>(rig, o)) {
    Impl& m = *impl_;
    rig.validate("tracker rig");
    if (rig.numShapes() < 1) throw InvalidInputError("tracker: the rig has no blendshapes");
    m.s = o.metresPerUnit > 0 ? o.metresPerUnit : millimetresPerUnit(rig.neutral.units) / 1000.0;
    if (o.samples < 10 || o.fitIterations < 1) throw InvalidInputError("tracker: samples >= 10 and fitIterations >= 1");
    m.n = rig.numShapes();
    const Eigen::MatrixX3d normals =
        rig.neutral.hasNormals() ? rig.neutral.normals : computeVertexNormals(rig.neutral.vertices, rig.neutral.triangles);
    std::vector<int> all(rig.numVertices());
    std::iota(all.begin(), all.end(), 0);
    m.fit.build(rig, normals, subsample(all, o.samples, 1), m.s);
    for (size_t j = 0; j < m.fit.index.size(); ++j) m.centre += m.fit.neutral.segment<3>(3 * j).cast<double>();
    m.centre /= static_cast<double>(std::max<size_t>(1, m.fit.index.size()));
    std::vector<int> rigid = rig.rigidVertices;
    if (o.rigidIcpOnly && static_cast<int>(rigid.size()) >= 50)
        m.rigid.build(rig, normals, subsample(rigid, o.rigidSamples, 2), m.s);
    else
        m.rigid.build(rig, normals, subsample(m.fit.index, o.rigidSamples, 2), m.s);
    const int V = rig.numVertices();
    m.fullNeutral.resize(3 * V);
    m.fullDeltas.resize(3 * V, m.n);
    for (int v = 0; v < V; ++v)
        for (int c = 0; c < 3; ++c) {
            m.fullNeutral[3 * v + c] = static_cast<float>(rig.neutral.vertices(v, c));
            for (int i = 0; i < m.n; ++i) m.fullDeltas(3 * v + c, i) = static_cast<float>(rig.deltas[i](v, c));
        }
    m.alpha = Eigen::VectorXd::Zero(m.n);
}

Tracker::~Tracker() = default;
const Rig& Tracker::rig() const { return impl_->rig; }
const TrackerOptions& Tracker::options() const { return impl_->opt; }
double Tracker::metresPerUnit() const { return impl_->s; }

void Tracker::reset() {
    Impl& m = *impl_;
    m.tracking = m.haveVelocity = false;
    m.smoother.reset();
    m.poseFilter.reset();
    m.alpha.setZero();
}

TrackResult Tracker::track(const Frame& frame) {
    Impl& m = *impl_;
    const auto tStart = Clock::now();
    TrackResult r;
    auto finish = [&](bool ok) {
        if (!ok) {
            r.status |= kTrackHeld;
            m.tracking = false;
            m.haveVelocity = false;
        }
        r.tracked = ok;
        r.weights = m.alpha;
        r.pose = m.lastPose;
        r.rawPose = m.lastRaw;
        if (m.opt.reconstruct) {
            const auto t0 = Clock::now();
            Eigen::VectorXf e = m.fullNeutral;
            for (int i = 0; i < m.n; ++i)
                if (m.alpha[i] != 0.0) e.noalias() += static_cast<float>(m.alpha[i]) * m.fullDeltas.col(i);
            r.vertices = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(e.data(), e.size() / 3, 3)
                             .cast<double>();
            r.timings.reconstruction = msSince(t0);
        }
        r.timings.total = msSince(tStart);
        return r;
    };
    if (!frame.ok() || frame.depth.type() != CV_32FC1 || frame.depth.cols != frame.intrinsics.width ||
        frame.depth.rows != frame.intrinsics.height) {
        r.status |= kTrackNoDepth;
        return finish(false);
    }
    if (!m.haveK || !(frame.intrinsics == m.K)) {
        m.K = frame.intrinsics;
        m.haveK = true;
        m.smoother.reset();
        m.tracking = false;
    }
    m.alphaFrame = m.alpha;
    // Predicted pose and work region.
    Pose pred = m.lastRaw;
    if (m.tracking && m.opt.predictMotion && m.haveVelocity) pred = (m.lastRaw * m.prevRaw.inverse()) * m.lastRaw;
    cv::Rect roi;
    if (m.tracking) roi = m.projectedBox(pred, m.K);
    auto t0 = Clock::now();
    const cv::Mat smoothed = m.smoother.pushCropped(frame.depth, roi);  // roi-sized (whole image when lost)
    r.timings.smoothing = msSince(t0);

    Pose pose;
    cv::Mat depth;  // the smoothed work region
    t0 = Clock::now();
    if (!m.tracking || roi.area() == 0) {
        if (!m.initialize(smoothed, r, pose, roi)) {
            r.timings.icp = msSince(t0);
            return finish(false);
        }
        depth = smoothed(roi);
        m.poseFilter.reset();
        m.haveVelocity = false;
    } else {
        depth = smoothed;
        const cv::Mat& sub = depth;
        if (cv::countNonZero(sub) < m.opt.minValidPixels) {
            r.status |= kTrackTooFewPixels;
            return finish(false);
        }
        const DepthPyramid pyr(sub, Impl::cropped(m.K, roi), std::max(1, m.opt.icp.levels));
        m.rigid.update(m.alpha);
        r.icp = projectiveIcp(m.rigid.positions, m.rigid.normals, pyr, pred, m.opt.icp);
        // The jump is measured where the head is: (icp * pred^-1).translation() would
        // also count the sweep of a rotation about the camera origin (a 9 deg pose
        // correction right after a re-initialization moved it 0.11 m and was flagged).
        const Pose jump = r.icp.pose * pred.inverse();
        const double jumpM = (r.icp.pose * m.centre - pred * m.centre).norm();
        if (r.icp.rmse > m.opt.maxIcpRmse || r.icp.correspondences < m.opt.minInlierFraction * m.rigid.index.size() ||
            jumpM > m.opt.maxPoseJump || rotationAngleDeg(jump) > m.opt.maxPoseJumpDeg) {
            r.status |= kTrackIcpDiverged;
            r.timings.icp = msSince(t0);
            return finish(false);
        }
        pose = r.icp.pose;
    }
    r.timings.icp = msSince(t0);
    const Intrinsics kr = Impl::cropped(m.K, roi);
    if (m.opt.jointIterations > 0) {
        // Pose and weights together (see fitWeights), after the ICP's coarse-to-fine pose.
        m.fitWeights(depth, kr, pose, frame, roi, r, m.opt.jointIterations, true);
    } else {
        m.fitWeights(depth, kr, pose, frame, roi, r, m.opt.fitIterations, false);
    }
    if (m.opt.jointIterations <= 0 && !m.opt.rigidIcpOnly && m.opt.poseRefinements > 0) {
        // Alternate: pose with the new expression (full resolution, warm), then weights again.
        const DepthPyramid fine(depth, kr, 1);
        ProjectiveIcpOptions ro = m.opt.icp;
        ro.levels = 1;
        for (int k = 0; k < m.opt.poseRefinements; ++k) {
            t0 = Clock::now();
            m.rigid.update(m.alpha);
            const ProjectiveIcpResult ri = projectiveIcp(m.rigid.positions, m.rigid.normals, fine, pose, ro);
            r.timings.icp += msSince(t0);
            if (ri.correspondences < m.opt.minInlierFraction * m.rigid.index.size() || ri.rmse > m.opt.maxIcpRmse) break;
            pose = ri.pose;
            r.icp.iterations += ri.iterations;
            r.icp.rmse = ri.rmse;
            r.icp.correspondences = ri.correspondences;
            m.fitWeights(depth, kr, pose, frame, roi, r, m.opt.fitIterations, false);
        }
    }
    // Commit the state.
    m.prevRaw = m.lastRaw;
    m.haveVelocity = m.tracking;
    m.lastRaw = pose;
    m.tracking = true;
    m.lastPose = m.poseFilter.filter(pose, frame.timestamp);
    return finish(true);
}

}  // namespace wrinkle
