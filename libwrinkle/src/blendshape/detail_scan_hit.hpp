// Private helper of the blendshape module: a usable point on a fused scan.
#pragma once

#include <Eigen/Core>

#include "wrinkle/blendshape/template_fit.hpp"

namespace wrinkle::detail {

/// The scan point closest to p (camera frame, metres) within maxDistance, with the
/// interpolated scan normal; ok = false when none, or when it lies on the scan's border.
struct ScanHit {
    bool ok = false;
    Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
};

inline ScanHit hitScan(const ScanTarget& t, const Eigen::Vector3d& p, double maxDistance) {
    ScanHit h;
    const ClosestPointHit c = t.closest->query(p, maxDistance);
    if (!c.found()) return h;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
        const int v = t.mesh.triangles(c.triangle, k);
        if (t.boundary[v]) return h;
        n += c.barycentric[k] * t.normals.row(v).transpose();
    }
    if (n.norm() < 1e-9) return h;
    h.ok = true;
    h.point = c.point;
    h.normal = n.normalized();
    return h;
}

/// Template vertices (template units and frame) to the camera: pose * (s * x).
inline Eigen::MatrixX3d toCamera(const Eigen::MatrixX3d& V, const Pose& pose, double s) {
    return ((pose.linear() * (s * V.transpose())).colwise() + pose.translation()).transpose();
}
/// The inverse of toCamera.
inline Eigen::MatrixX3d toTemplate(const Eigen::MatrixX3d& C, const Pose& pose, double s) {
    return ((pose.linear().transpose() * (C.transpose().colwise() - pose.translation())) / s).transpose();
}

}  // namespace wrinkle::detail
