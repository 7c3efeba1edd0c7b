// Template fitting to a fused scan: landmark pose, linear model fit, normal refinement.
#include "wrinkle/geometry/rigid_align.hpp"
#include "wrinkle/blendshape/template_fit.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "blendshape/detail_scan_hit.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/laplacian_smoothing.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"

namespace wrinkle {

int ScanTarget::validLandmarks() const { return static_cast<int>(std::count(landmarkValid.begin(), landmarkValid.end(), true)); }

std::string ModelFitResult::report() const {
    std::ostringstream s;
    s << "model fit: " << coefficients.size() << " coefficients, rms " << rmsMm << " mm on " << correspondences
      << " points";
    return s.str();
}

ScanTarget makeScanTarget(const FusedScan& scan) {
    ScanTarget t;
    t.mesh = fusedScanMesh(scan);
    t.normals = computeVertexNormals(t.mesh.vertices, t.mesh.triangles);
    for (int i = 0; i < t.mesh.numVertices(); ++i)
        if (t.normals.row(i).dot(t.mesh.vertices.row(i)) > 0) t.normals.row(i) *= -1.0;  // face the camera
    t.boundary = boundaryVertices(t.mesh.triangles, t.mesh.numVertices());
    t.closest = std::make_shared<MeshClosestPoint>(t.mesh.vertices, t.mesh.triangles);
    for (const auto& px : scan.landmarks) {
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        const bool ok = liftToScan(scan, px, p);
        t.landmarks.push_back(p);
        t.landmarkValid.push_back(ok);
    }
    return t;
}

namespace {

using detail::hitScan;
using detail::ScanHit;

std::vector<int> landmarkPairs(const std::vector<int>& landmarkVertices, const ScanTarget& t, int nv) {
    std::vector<int> ids;  // landmark indices usable (non-contour, lifted)
    const int n = std::min<int>(static_cast<int>(landmarkVertices.size()), static_cast<int>(t.landmarks.size()));
    for (int k = 17; k < n; ++k)
        if (t.landmarkValid[k] && landmarkVertices[k] >= 0 && landmarkVertices[k] < nv) ids.push_back(k);
    return ids;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return m;
}

}  // namespace

bool poseFromLandmarks(const Eigen::MatrixX3d& V, const std::vector<int>& landmarkVertices, double s,
                       const ScanTarget& t, Pose& pose) {
    const std::vector<int> ids = landmarkPairs(landmarkVertices, t, static_cast<int>(V.rows()));
    if (ids.size() < 4) return false;
    Eigen::MatrixX3d A(ids.size(), 3), B(ids.size(), 3);
    for (size_t i = 0; i < ids.size(); ++i) {
        A.row(i) = s * V.row(landmarkVertices[ids[i]]);
        B.row(i) = t.landmarks[ids[i]].transpose();
    }
    pose = rigidAlign(A, B);
    return pose.matrix().allFinite();
}

Pose frontalGuessPose(const Eigen::MatrixX3d& V, double s, const ScanTarget& t) {
    Pose pose = Pose::Identity();
    pose.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
    const Eigen::Vector3d lo = s * V.colwise().minCoeff().transpose(), hi = s * V.colwise().maxCoeff().transpose();
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    const Eigen::Vector3d scanCentroid = t.mesh.vertices.colwise().mean().transpose();
    const double front = t.mesh.vertices.col(2).minCoeff();
    // Template front (max z) at the scan's nearest depth, bounding-box centre on the scan's centroid in x, y.
    const Eigen::Vector3d c = pose.linear() * centre;
    pose.translation() = Eigen::Vector3d(scanCentroid.x() - c.x(), scanCentroid.y() - c.y(), front + hi.z());
    return pose;
}

ModelFitResult fitLinearModel(const Eigen::MatrixX3d& base, const std::vector<Eigen::MatrixX3d>& basis,
                              const Eigen::MatrixX3i& F, double s, const Pose& initial, const ScanTarget& target,
                              const std::vector<int>& landmarkVertices, const ModelFitOptions& o,
                              const std::vector<int>& fitVertices) {
    const int nv = static_cast<int>(base.rows());
    const int K = static_cast<int>(basis.size());
    for (const auto& b : basis)
        if (b.rows() != nv) throw InvalidInputError("fitLinearModel: a basis shape's vertex count differs from the base");
    if (!target.closest) throw InvalidInputError("fitLinearModel: empty scan target");
    std::vector<int> cand = fitVertices;
    if (cand.empty()) {
        cand.resize(nv);
        for (int i = 0; i < nv; ++i) cand[i] = i;
    }
    std::vector<int> samples;
    const size_t step = std::max<size_t>(1, cand.size() / std::max(1, o.samples));
    for (size_t i = 0; i < cand.size(); i += step) samples.push_back(cand[i]);
    const std::vector<int> lms = landmarkPairs(landmarkVertices, target, nv);
    const int P = K + (o.solvePose ? 6 : 0);
    const double cosGate = std::cos(o.maxNormalAngleDeg * M_PI / 180.0);
    const double sMm = 1000.0 * s;

    ModelFitResult res;
    res.coefficients = Eigen::VectorXd::Zero(K);
    res.pose = initial;
    Eigen::MatrixX3d V = base;
    for (int it = 0; it < o.iterations; ++it) {
        const double frac = o.iterations > 1 ? static_cast<double>(it) / (o.iterations - 1) : 1.0;
        const double gate = 1e-3 * o.maxDistanceMm * (3.0 - 2.0 * frac);
        const Eigen::Matrix3d R = res.pose.linear();
        const Eigen::Vector3d tMm = 1000.0 * res.pose.translation();
        const Eigen::MatrixX3d N = computeVertexNormals(V, F);
        Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P);
        Eigen::VectorXd g = Eigen::VectorXd::Zero(P);
        std::vector<int> used;
        std::vector<ScanHit> hits;
        for (int vi : samples) {
            const Eigen::Vector3d p = s * (R * V.row(vi).transpose()) + res.pose.translation();
            const ScanHit h = hitScan(target, p, gate);
            if (!h.ok) continue;
            if (std::abs((R * N.row(vi).transpose()).dot(h.normal)) < cosGate) continue;
            used.push_back(vi);
            hits.push_back(h);
        }
        double sumSq = 0;
        const double wData = used.empty() ? 0.0 : 1.0 / used.size();
        Eigen::VectorXd J(P);
        for (size_t u = 0; u < used.size(); ++u) {
            const int vi = used[u];
            const Eigen::Vector3d n = hits[u].normal;
            const Eigen::Vector3d p = sMm * (R * V.row(vi).transpose()) + tMm;
            const double r = n.dot(p - 1000.0 * hits[u].point);
            sumSq += r * r;
            for (int k = 0; k < K; ++k) J[k] = n.dot(sMm * (R * basis[k].row(vi).transpose()));
            if (o.solvePose) {
                J.segment<3>(K) = p.cross(n);
                J.segment<3>(K + 3) = n;
            }
            H.noalias() += wData * J * J.transpose();
            g.noalias() += wData * J * r;
        }
        const double wLand = lms.empty() ? 0.0 : o.landmarkWeight / lms.size();
        Eigen::MatrixXd JL(3, P);
        for (int k : lms) {
            const int vi = landmarkVertices[k];
            const Eigen::Vector3d p = sMm * (R * V.row(vi).transpose()) + tMm;
            const Eigen::Vector3d r = p - 1000.0 * target.landmarks[k];
            for (int q = 0; q < K; ++q) JL.col(q) = sMm * (R * basis[q].row(vi).transpose());
            if (o.solvePose) {
                JL.block<3, 3>(0, K) = -skew(p);
                JL.block<3, 3>(0, K + 3) = Eigen::Matrix3d::Identity();
            }
            H.noalias() += wLand * JL.transpose() * JL;
            g.noalias() += wLand * JL.transpose() * r;
        }
        for (int k = 0; k < K; ++k) {
            H(k, k) += o.regularization;
            g[k] += o.regularization * res.coefficients[k];
        }
        for (int p = K; p < P; ++p) H(p, p) += 1e-6;
        res.correspondences = static_cast<int>(used.size());
        res.rmsMm = used.empty() ? 0.0 : std::sqrt(sumSq / used.size());
        if (used.size() < 10 && lms.size() < 4) break;
        const Eigen::VectorXd delta = -H.ldlt().solve(g);
        if (!delta.allFinite()) break;
        for (int k = 0; k < K; ++k)
            res.coefficients[k] = std::clamp(res.coefficients[k] + delta[k], o.minCoefficient, o.maxCoefficient);
        if (o.solvePose) {
            const Eigen::Vector3d w = delta.segment<3>(K);
            Pose upd = Pose::Identity();
            if (w.norm() > 0) upd.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
            upd.translation() = 1e-3 * delta.segment<3>(K + 3);
            res.pose = upd * res.pose;
        }
        V = base;
        for (int k = 0; k < K; ++k)
            if (res.coefficients[k] != 0) V += res.coefficients[k] * basis[k];
    }
    res.vertices = V;
    return res;
}

Eigen::MatrixX3d refineAlongNormals(const Eigen::MatrixX3d& X, const Eigen::MatrixX3i& F, const ScanTarget& target,
                                    const NormalRefineOptions& o, double* meanOffsetMm) {
    if (!target.closest) throw InvalidInputError("refineAlongNormals: empty scan target");
    const int nv = static_cast<int>(X.rows());
    Eigen::MatrixX3d V = X;
    const double cosGate = std::cos(o.maxNormalAngleDeg * M_PI / 180.0);
    const double maxD = 1e-3 * o.maxDistanceMm, maxT = 1e-3 * o.maxTangentialMm;
    LaplacianSmoothOptions lo;
    lo.iterations = o.smoothIterations;
    lo.step = 0.5;
    lo.fixBoundary = false;
    double total = 0;
    for (int round = 0; round < o.rounds; ++round) {
        const Eigen::MatrixX3d N = computeVertexNormals(V, F);
        Eigen::MatrixXd field = Eigen::MatrixXd::Zero(nv, 2);
        for (int i = 0; i < nv; ++i) {
            const Eigen::Vector3d p = V.row(i).transpose(), n = N.row(i).transpose();
            if (o.minViewCos > -1 && -n.dot(p) < o.minViewCos * p.norm()) continue;
            const ScanHit h = hitScan(target, p, 2 * maxD);
            if (!h.ok) continue;
            const double c = n.dot(h.normal);
            if (std::abs(c) < cosGate) continue;
            const double d = h.normal.dot(h.point - p) / c;  // along n onto the scan's tangent plane
            if (std::abs(d) > maxD) continue;
            if ((p + d * n - h.point).norm() > maxT) continue;
            field(i, 0) = d;
            field(i, 1) = 1.0;
        }
        const Eigen::MatrixXd sm = o.smoothIterations > 0 ? laplacianSmooth(V, F, field, lo).values : field;
        double sum = 0;
        for (int i = 0; i < nv; ++i) {
            if (sm(i, 1) < 1e-3) continue;
            const double d = sm(i, 0) / sm(i, 1) * std::min(1.0, sm(i, 1) / o.fadeWeight);  // fade out far from data
            V.row(i) += d * N.row(i);
            sum += std::abs(d);
        }
        total = sum / std::max(1, nv);
    }
    if (meanOffsetMm) *meanOffsetMm = 1000.0 * total;
    return V;
}

}  // namespace wrinkle
