// Private helper of the renderer: the shading normal of a surface displaced by a UV height map.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace wrinkle::detail {

/// The normal of S = P + h n at a point of the triangle (pa, pb, pc) (camera space, metres)
/// with UVs (ua, ub, uc), unit interpolated normal `n` and height derivatives hu, hv (mm per UV
/// unit): S_u x S_v = Pu x Pv + h_v (Pu x n) + h_u (n x Pv), oriented like `n`, unit. `n` itself
/// when the triangle's UV map is degenerate or the result is not finite.
inline Eigen::Vector3d tiltedNormal(const Eigen::Vector3d& pa, const Eigen::Vector3d& pb, const Eigen::Vector3d& pc,
                                    const Eigen::Vector2d& ua, const Eigen::Vector2d& ub, const Eigen::Vector2d& uc,
                                    const Eigen::Vector3d& n, double hu, double hv) {
    const Eigen::Vector2d d1 = ub - ua, d2 = uc - ua;
    const double det = d1.x() * d2.y() - d2.x() * d1.y();
    if (!(std::abs(det) > 1e-14)) return n;
    const Eigen::Vector3d e1 = pb - pa, e2 = pc - pa;
    // [e1 e2] = [Pu Pv] [d1 d2]  =>  [Pu Pv] = [e1 e2] [d1 d2]^-1
    const Eigen::Vector3d Pu = (e1 * d2.y() - e2 * d1.y()) / det;
    const Eigen::Vector3d Pv = (-e1 * d2.x() + e2 * d1.x()) / det;
    const Eigen::Vector3d Nuv = Pu.cross(Pv);
    const double J = Nuv.norm();
    const double sgn = Nuv.dot(n) >= 0 ? 1.0 : -1.0;
    const Eigen::Vector3d np = sgn * (J * sgn * n + 1e-3 * hv * Pu.cross(n) + 1e-3 * hu * n.cross(Pv));  // h in metres
    if (np.squaredNorm() > 0 && std::isfinite(np.squaredNorm())) return np.normalized();
    return n;
}

}  // namespace wrinkle::detail
