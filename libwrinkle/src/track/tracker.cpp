// The per-frame tracker (paper 4.1): smoothing -> rigid ICP on the smoothed depth -> NNLS weights
// (+ joint pose step) on the raw frame -> pose filter -> E.
#include "wrinkle/track/tracker.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "tracker_impl.hpp"
#include "wrinkle/capture/depth_points.hpp"
#include "wrinkle/capture/face_crop.hpp"
#include "wrinkle/error.hpp"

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

using track_detail::Clock;
using track_detail::msSince;
using track_detail::subsample;

cv::Rect Tracker::Impl::projectedBox(const Pose& pose, const Intrinsics& k) {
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

Intrinsics Tracker::Impl::cropped(const Intrinsics& k, const cv::Rect& roi) {
    Intrinsics c = k;
    c.cx -= roi.x;
    c.cy -= roi.y;
    c.width = roi.width;
    c.height = roi.height;
    return c;
}

bool Tracker::Impl::initialize(const cv::Mat& depth, TrackResult& r, Pose& pose, cv::Rect& roi) {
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
    if (o.sampleMinNormalZ >= -1) {
        std::vector<int> front;
        for (int v : all)
            if (normals(v, 2) >= o.sampleMinNormalZ) front.push_back(v);
        if (static_cast<int>(front.size()) >= o.samples) all = std::move(front);
    }
    m.fit.build(rig, normals, subsample(all, o.samples, 1), m.s);
    for (size_t j = 0; j < m.fit.index.size(); ++j) m.centre += m.fit.neutral.segment<3>(3 * j).cast<double>();
    m.centre /= static_cast<double>(std::max<size_t>(1, m.fit.index.size()));
    m.landmarks.build(rig);
    if (o.lidContourWeight > 0) m.lids = track_detail::buildLidContours(rig, o.lidContourRings);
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
    m.fullDeltaRuns.build(m.fullDeltas);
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
    m.landmarkBias.clear();
    m.landmarkBiasCount = 0;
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
            Eigen::VectorXf& e = m.recon;
            e = m.fullNeutral;  // into the buffer of the last frame
            for (int i = 0; i < m.n; ++i)
                if (m.alpha[i] != 0.0) m.fullDeltaRuns.axpy(i, static_cast<float>(m.alpha[i]), m.fullDeltas, e);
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
    // The weight fit's depth: the current raw frame's work region unless
    // smoothedDepthForWeights (the temporal average is for the ICP's pose).
    const cv::Mat fitDepth = m.opt.smoothedDepthForWeights ? depth : frame.depth(roi);
    if (m.opt.jointIterations > 0) {
        // Pose and weights together (see fitWeights), after the ICP's coarse-to-fine pose.
        m.fitWeights(fitDepth, kr, pose, frame, roi, r, m.opt.jointIterations, true);
    } else {
        m.fitWeights(fitDepth, kr, pose, frame, roi, r, m.opt.fitIterations, false);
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
            m.fitWeights(fitDepth, kr, pose, frame, roi, r, m.opt.fitIterations, false);
        }
    }
    // Commit the state.
    m.prevRaw = m.lastRaw;
    m.haveVelocity = m.tracking;
    m.lastRaw = pose;
    m.tracking = true;
    m.lastPose = m.poseFilter.filter(pose, frame.timestamp);
    if (m.opt.landmarkWeight > 0) m.updateLandmarkBias(frame, pose);
    return finish(true);
}

}  // namespace wrinkle
