// Projective point-to-plane ICP (Rusinkiewicz & Levoy 2001, "Efficient variants of the ICP algorithm").
#include "wrinkle/registration/rigid_icp.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "detail/projective_match.hpp"
#include "wrinkle/capture/depth_points.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

DepthPyramid::DepthPyramid(const cv::Mat& depth, const Intrinsics& k, int levels, float maxDepthJump)
    : jump_(maxDepthJump) {
    if (levels < 1) throw InvalidInputError("DepthPyramid: levels must be >= 1");
    if (depth.empty() || depth.type() != CV_32FC1)
        throw InvalidInputError("DepthPyramid: depth must be a non-empty CV_32FC1 image in metres");
    if (depth.cols != k.width || depth.rows != k.height)
        throw InvalidInputError("DepthPyramid: depth size differs from the intrinsics");
    depth_.push_back(depth);
    k_.push_back(k);
    for (int l = 1; l < levels; ++l) {
        if (depth_.back().cols < 16 || depth_.back().rows < 16) break;
        depth_.push_back(downsampleDepth(depth_.back(), maxDepthJump));
        Intrinsics kk = k_.back().scaled(0.5);
        kk.width = depth_.back().cols;
        kk.height = depth_.back().rows;
        k_.push_back(kk);
    }
}

std::string ProjectiveIcpResult::report() const {
    std::ostringstream os;
    os << "icp: " << (converged ? "converged" : "NOT converged") << " after " << iterations << " iterations, rmse "
       << rmse * 1000 << " mm on " << correspondences << " points, " << seconds * 1000 << " ms";
    return os.str();
}

double rotationAngleDeg(const Pose& pose) {
    return Eigen::AngleAxisd(pose.linear()).angle() * 180.0 / M_PI;
}

namespace {

struct Corr {
    Eigen::Vector3f p, m;
    float r;
};

ProjectiveIcpResult runIcp(const Eigen::Vector3f* src, const Eigen::Vector3f* srcN, size_t n, const DepthPyramid& target,
                           const Pose& initial, const ProjectiveIcpOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    if (target.levels() < 1) throw InvalidInputError("projectiveIcp: empty target");
    ProjectiveIcpResult res;
    Pose pose = initial;
    const int levels = std::max(1, std::min(o.levels, target.levels()));
    const float cosGate = static_cast<float>(std::cos(o.maxNormalAngleDeg * M_PI / 180.0));
    std::vector<Corr> corr;
    corr.reserve(n);
    std::vector<float> absr;
    for (int level = levels - 1; level >= 0; --level) {
        const cv::Mat& depth = target.depth(level);
        const Intrinsics& k = target.intrinsics(level);
        const float gate = static_cast<float>(o.maxDistance * std::pow(2.0, level));
        const int iters = o.iterations.empty() ? 10
                                               : o.iterations[std::min<size_t>(level, o.iterations.size() - 1)];
        const detail::FastIntrinsics fk(k);
        const float jump = target.maxDepthJump();
        bool levelConverged = false;
        for (int it = 0; it < iters; ++it) {
            ++res.iterations;
            const Eigen::Matrix3f R = pose.linear().cast<float>();
            const Eigen::Vector3f t = pose.translation().cast<float>();
            corr.clear();
            for (size_t i = 0; i < n; ++i) {
                const Eigen::Vector3f p = R * src[i] + t;
                Eigen::Vector3f q, m;
                if (!detail::projectiveMatch(depth, fk, p, gate * gate, jump, q, m)) continue;
                if (srcN && (R * srcN[i]).dot(m) < cosGate) continue;
                corr.push_back({p, m, m.dot(p - q)});
            }
            float thr = gate;
            if (o.outlierSigmas > 0 && corr.size() >= 8) {
                absr.resize(corr.size());
                for (size_t i = 0; i < corr.size(); ++i) absr[i] = std::abs(corr[i].r);
                std::nth_element(absr.begin(), absr.begin() + absr.size() / 2, absr.end());
                thr = std::max(static_cast<float>(o.minOutlierThreshold),
                               static_cast<float>(o.outlierSigmas * 1.4826) * absr[absr.size() / 2]);
            }
            Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
            Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
            double sse = 0;
            int used = 0;
            Eigen::Matrix<float, 6, 6> Af = Eigen::Matrix<float, 6, 6>::Zero();
            Eigen::Matrix<float, 6, 1> bf = Eigen::Matrix<float, 6, 1>::Zero();
            for (const Corr& c : corr) {
                if (std::abs(c.r) > thr) continue;
                Eigen::Matrix<float, 6, 1> J;
                J.head<3>() = c.p.cross(c.m);
                J.tail<3>() = c.m;
                for (int c2 = 0; c2 < 6; ++c2)  // Af += J J^T, upper triangle (inline: Eigen's rankUpdate is a call per point)
                    for (int c1 = 0; c1 <= c2; ++c1) Af(c1, c2) += J[c2] * J[c1];
                bf -= J * c.r;
                sse += static_cast<double>(c.r) * c.r;
                ++used;
                if ((used & 1023) == 0) {  // flush to double every 1024 terms for accuracy
                    A += Af.cast<double>();
                    b += bf.cast<double>();
                    Af.setZero();
                    bf.setZero();
                }
            }
            A += Af.cast<double>();
            b += bf.cast<double>();
            A = A.selfadjointView<Eigen::Upper>();
            res.correspondences = used;
            res.rmse = used > 0 ? std::sqrt(sse / used) : 0.0;
            if (used < o.minCorrespondences) break;
            A.diagonal().array() += o.regularization * std::max(1.0, A.diagonal().maxCoeff());
            const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
            if (!x.allFinite()) break;
            const Eigen::Vector3d w = x.head<3>(), vtr = x.tail<3>();
            Pose delta = Pose::Identity();
            const double angle = w.norm();
            if (angle > 0) delta.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
            delta.translation() = vtr;
            pose = delta * pose;
            if (vtr.norm() < o.convergeTranslation && angle * 180.0 / M_PI < o.convergeRotationDeg) {
                levelConverged = true;
                break;
            }
        }
        if (level == 0) res.converged = levelConverged && res.correspondences >= o.minCorrespondences;
    }
    // Orthonormalize against drift.
    Eigen::Quaterniond q(pose.linear());
    q.normalize();
    pose.linear() = q.toRotationMatrix();
    res.pose = pose;
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
}

}  // namespace

ProjectiveIcpResult projectiveIcp(const std::vector<Eigen::Vector3f>& source,
                                  const std::vector<Eigen::Vector3f>& sourceNormals, const DepthPyramid& target,
                                  const Pose& initial, const ProjectiveIcpOptions& options) {
    if (!sourceNormals.empty() && sourceNormals.size() != source.size())
        throw InvalidInputError("projectiveIcp: source normals and points differ in count");
    return runIcp(source.data(), sourceNormals.empty() ? nullptr : sourceNormals.data(), source.size(), target,
                  initial, options);
}

ProjectiveIcpResult projectiveIcp(const Eigen::MatrixX3d& source, const Eigen::MatrixX3d& sourceNormals,
                                  const DepthPyramid& target, const Pose& initial,
                                  const ProjectiveIcpOptions& options) {
    if (sourceNormals.rows() != 0 && sourceNormals.rows() != source.rows())
        throw InvalidInputError("projectiveIcp: source normals and points differ in count");
    if (!source.allFinite()) throw InvalidInputError("projectiveIcp: source has non-finite points");
    std::vector<Eigen::Vector3f> p(source.rows()), nn(sourceNormals.rows());
    for (Eigen::Index i = 0; i < source.rows(); ++i) p[i] = source.row(i).transpose().cast<float>();
    for (Eigen::Index i = 0; i < sourceNormals.rows(); ++i) nn[i] = sourceNormals.row(i).transpose().cast<float>();
    return projectiveIcp(p, nn, target, initial, options);
}

}  // namespace wrinkle
