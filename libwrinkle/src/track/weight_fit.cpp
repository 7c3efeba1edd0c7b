// The tracker's weight fit (paper 4.1, Eq. 2): projective point-to-plane
// correspondences (depth normals over a 5x5 window, fitNormalRadiusPx; depth points averaged over 3x3,
// fitDepthRadiusPx), optional 2D landmarks, temporal / ridge / L1 priors, NNLS on
// the weights, jointly with a Gauss-Newton pose step (tracker_impl.hpp).
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "depth_noise_weight.hpp"
#include "gram.hpp"
#include "detail/projective_match.hpp"
#include "tracker_impl.hpp"
#include "wrinkle/track/nnls.hpp"

namespace wrinkle {

using track_detail::Clock;
using track_detail::msSince;
using track_detail::RowMatrixXf;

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
void Tracker::Impl::fitWeights(const cv::Mat& depth, const Intrinsics& k, Pose& pose, const Frame& frame, const cv::Rect& roi,
                                  TrackResult& r, int iterations, bool solvePose) {
    const Eigen::VectorXd& prev = alphaFrame;
    const detail::FastIntrinsics fk(k);
    const float gate2 = static_cast<float>(opt.maxCorrespondenceDistance * opt.maxCorrespondenceDistance);
    const int S = static_cast<int>(fit.index.size());
    const int P = solvePose ? 6 : 0, D = P + n;
    // [pose | weights], mm per (rad, m | unit weight): the Impl's buffers, only rows [0, C) are read.
    RowMatrixXf& J = fitJ;
    if (J.rows() != S || J.cols() != D) J.resize(S, D);
    Eigen::VectorXf& r0 = fitR0;
    if (r0.size() != S) r0.resize(S);
    std::vector<float> absr;
    std::vector<float> sigma(opt.fitNoiseWeighting > 0 ? S : 0);  // per row, mm
    NnlsOptions no;
    no.upperBound = opt.upperBound;
    const float depthGate = static_cast<float>(opt.fitDepthGateMm * 1e-3);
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
            Eigen::Vector2i px;  // p's pixel (projectiveMatch's projection, not made again)
            if (!detail::projectiveMatch(depth, fk, p, gate2, 0.02f, q, m, &px)) continue;
            if ((R * fit.normals[j]).dot(m) < 0.5f) continue;
            // The wider window's normal where it is defined.
            if (opt.fitNormalRadiusPx >= 2)
                track_detail::windowNormal(depth, fk, px.x(), px.y(), opt.fitNormalRadiusPx, 0.02f, m);
            // The window's mean depth point: the pixel noise averaged.
            if (opt.fitDepthRadiusPx > 0) track_detail::windowDepthPoint(depth, fk, px.x(), px.y(), opt.fitDepthRadiusPx, depthGate, q);
            const Eigen::Vector3f mr = Rt * m * 1000.0f;  // mm per metre of model displacement
            if (P) {
                J.row(C).head<3>() = 1000.0f * p.cross(m).transpose();
                J.row(C).segment<3>(3) = 1000.0f * m.transpose();
            }
            // mr . (the sample's 3 x n deltas), element by element in the order x, y, z (as
            // Eigen's expression of the three rows did: the same products and sums).
            {
                float* out = J.row(C).data() + P;
                const float *dx = fit.deltas.row(3 * j).data(), *dy = dx + n, *dz = dy + n;
                const float ax = mr.x(), ay = mr.y(), az = mr.z();
                for (int i = 0; i < n; ++i) out[i] = ax * dx[i] + ay * dy[i] + az * dz[i];
            }
            r0[C] = 1000.0f * m.dot(p - q);
            if (opt.fitNoiseWeighting > 0)
                sigma[C] = track_detail::depthRowSigmaMm(q.z(), -m.dot(q) / q.norm(), opt.fitNoiseWeighting);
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
            if (kept != c) {
                J.row(kept) = J.row(c), r0[kept] = r0[c];
                if (!sigma.empty()) sigma[kept] = sigma[c];
            }
            sse += static_cast<double>(r0[kept]) * r0[kept];
            ++kept;
        }
        // Row weights (noise model, Huber), mean 1: J and r0 rows scaled by sqrt(w).
        if (kept > 0 && (!sigma.empty() || opt.fitHuberMm > 0)) {
            absr.resize(std::max<std::size_t>(absr.size(), kept));
            double sum = 0;
            for (int c = 0; c < kept; ++c) {
                float w = sigma.empty() ? 1.f : 1.f / (sigma[c] * sigma[c]);
                const float ar = std::abs(r0[c]);
                if (opt.fitHuberMm > 0 && ar > opt.fitHuberMm) w *= static_cast<float>(opt.fitHuberMm) / ar;
                absr[c] = w;
                sum += w;
            }
            const float norm = sum > 0 ? static_cast<float>(kept / sum) : 1.f;
            for (int c = 0; c < kept; ++c) {
                const float sw = std::sqrt(absr[c] * norm);
                J.row(c) *= sw;
                r0[c] *= sw;
            }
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
        track_detail::addGramLower(J.data(), kept, D, D, Gf);  // = selfadjointView<Lower>().rankUpdate(Jk^T)
        Eigen::MatrixXd G = Gf.selfadjointView<Eigen::Lower>().toDenseMatrix().cast<double>() / kept;
        Eigen::VectorXd h = (Jk.transpose() * (Jk * x0 - r0.head(kept))).cast<double>() / kept;
        if (opt.landmarkWeight > 0 && !frame.landmarks.empty() &&
            frame.landmarks.size() == rig.landmarkVertices.size())
            addLandmarks(frame, pose, roi, P, G, h);
        r.holeEdges = 0;
        r.lidColumns = 0;
        if (opt.holeEdgeWeight > 0) addHoleEdges(depth, k, pose, P, G, h, r);
        if (opt.lidContourWeight > 0 && !lids.empty() &&
            (opt.lidContourRounds <= 0 || it >= iterations - opt.lidContourRounds)) {
            addLidContours(depth, k, pose, P, G, h, r);
        }
        r.timings.correspondences += msSince(t0);
        t0 = Clock::now();
        G.bottomRightCorner(n, n).diagonal().array() += opt.smoothness + opt.regularization;
        h.tail(n) += opt.smoothness * prev;
        // L1 on alpha >= 0 is linear: lambda_1 * sum(alpha). Reweighted (Candes, Wakin,
        // Boyd 2008) by the last frame's weight, so shapes in use are biased less.
        // Capped per shape by sparsityCap * e_i, e_i = G_ii (the shape's mean squared
        // depth motion per unit weight): a weight threshold of at most sparsityCap, so
        // that a shape moving few samples (lids, lips) is not switched off outright.
        if (opt.sparsity > 0) {
            const double eps = opt.sparsityReweight;
            for (int i = 0; i < n; ++i) {
                double l1 = opt.sparsity;
                if (opt.sparsityCap > 0) l1 = std::min(l1, opt.sparsityCap * G(P + i, P + i));
                h[P + i] -= eps > 0 ? l1 * eps / (eps + std::max(0.0, prev[i])) : l1;
            }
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
        ++r.fitRounds;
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
// translation) of the joint solve. The landmarks' rows are packed (landmarks, a
// LandmarkSet) and their Gram is one symmetric rank update: the dense product
// with 57 shapes cost about 0.1 ms per round.
void Tracker::Impl::addLandmarks(const Frame& frame, const Pose& pose, const cv::Rect&, int P, Eigen::MatrixXd& G,
                  Eigen::VectorXd& h) {
    const Intrinsics& k = frame.intrinsics;
    const Eigen::Matrix3d R = pose.linear();
    const int L = landmarks.size();
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * L, P + n);
    Eigen::VectorXd b(2 * L);
    int rows = 0;
    for (int l = 0; l < L; ++l) {
        Eigen::Vector2d obs = frame.landmarks[l];
        if (static_cast<int>(landmarkBias.size()) == L && landmarkBiasCount > 0) obs -= landmarkBias[l];
        if (!obs.allFinite()) continue;
        const Eigen::Vector3d p = pose * (s * landmarks.position(l, alpha));
        if (!(p.z() > 0)) continue;
        Eigen::Matrix<double, 2, 3> Jp;
        Jp << k.fx / p.z(), 0, -k.fx * p.x() / (p.z() * p.z()), 0, k.fy / p.z(), -k.fy * p.y() / (p.z() * p.z());
        const Eigen::Matrix<double, 2, 3> JpR = s * (Jp * R);
        const std::vector<int>& sh = landmarks.shapes[l];
        Eigen::Vector2d jla = Eigen::Vector2d::Zero();  // J_l alpha
        for (size_t c = 0; c < sh.size(); ++c) {
            const Eigen::Vector2d col = JpR * landmarks.deltas[l].col(static_cast<Eigen::Index>(c));
            A.block<2, 1>(rows, P + sh[c]) = col;
            jla += alpha[sh[c]] * col;
        }
        const Eigen::Vector2d res = k.project(p) - obs;
        if (P) {  // p + w x p + v: d p / d w = -[p]x, d p / d v = I
            Eigen::Matrix3d px;
            px << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
            A.block<2, 3>(rows, 0) = -Jp * px;
            A.block<2, 3>(rows, 3) = Jp;
        }
        b.segment(rows, 2) = jla - res;
        // Huber: a landmark farther than landmarkHuberPx counts linearly (a detector's
        // stray point, e.g. dlib's lip contour on a wide-open mouth).
        const double rn = res.norm();
        if (opt.landmarkHuberPx > 0 && rn > opt.landmarkHuberPx) {
            const double hw = std::sqrt(opt.landmarkHuberPx / rn);
            A.middleRows(rows, 2) *= hw;
            b.segment(rows, 2) *= hw;
        }
        rows += 2;
    }
    if (rows == 0) return;
    const double w = opt.landmarkWeight / (rows / 2);
    // The Gram in float by the depth rows' kernel (gram.hpp; the double rank update with
    // SSE2 was about 0.03 ms per round with 57 shapes), the right side in double.
    const track_detail::RowMatrixXf Af = (std::sqrt(w) * A.topRows(rows)).cast<float>();
    Eigen::MatrixXf Gl = Eigen::MatrixXf::Zero(P + n, P + n);
    track_detail::addGramLower(Af.data(), rows, P + n, P + n, Gl);
    G += Gl.cast<double>().selfadjointView<Eigen::Lower>();
    h.noalias() += w * (A.topRows(rows).transpose() * b.head(rows));
}

void Tracker::Impl::updateLandmarkBias(const Frame& frame, const Pose& pose) {
    const int L = landmarks.size();
    if (opt.landmarkBiasFrames <= 0 || L == 0 || static_cast<int>(frame.landmarks.size()) != L) return;
    if (static_cast<int>(landmarkBias.size()) != L) landmarkBias.assign(L, Eigen::Vector2d::Zero()), landmarkBiasCount = 0;
    // Running mean over the first landmarkBiasFrames frames, then an exponential
    // average with the same horizon.
    const double rate = 1.0 / std::min(landmarkBiasCount + 1, opt.landmarkBiasFrames);
    const Intrinsics& k = frame.intrinsics;
    for (int l = 0; l < L; ++l) {
        if (!frame.landmarks[l].allFinite()) continue;
        const Eigen::Vector3d p = pose * (s * landmarks.position(l, alpha));
        if (!(p.z() > 0)) continue;
        landmarkBias[l] += rate * ((frame.landmarks[l] - k.project(p)) - landmarkBias[l]);
    }
    ++landmarkBiasCount;
}

}  // namespace wrinkle
