/// \file geometry/closest_point.hpp
/// Exact closest point on a triangle mesh: an axis-aligned bounding-box tree
/// (BVH) over the triangles plus the exact point-triangle test. Used by the
/// exemplar height bake (paper 3.1, "closest point searching"), registration
/// without shared connectivity, and displacement.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <vector>

namespace wrinkle {

/// Closest point on triangle (a, b, c) to p. Writes barycentric weights
/// (w_a, w_b, w_c, summing to 1) to `bary` when non-null. Degenerate triangles
/// are handled (the closest point on their edges is returned).
Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c, Eigen::Vector3d* bary = nullptr);

/// One closest-point answer.
struct ClosestPointHit {
    int triangle = -1;                                   ///< index into the triangles; -1 = none within range
    Eigen::Vector3d point = Eigen::Vector3d::Zero();     ///< the closest point, mesh units
    Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  ///< weights of the triangle's 3 vertices
    double distance = std::numeric_limits<double>::infinity();  ///< |p - point|, mesh units

    bool found() const { return triangle >= 0; }
};

/// A BVH over a fixed triangle mesh. Build once (O(F log F)), query many times
/// (about O(log F) each). Queries are const and thread-safe.
class MeshClosestPoint {
public:
    /// \param vertices  #V x 3 positions (copied)
    /// \param triangles #F x 3 vertex indices (copied); throws InvalidInputError when
    ///                  empty or out of range.
    MeshClosestPoint(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles);
    ~MeshClosestPoint();
    MeshClosestPoint(MeshClosestPoint&&) noexcept;
    MeshClosestPoint& operator=(MeshClosestPoint&&) noexcept;

    /// The closest point to `p` no farther than `maxDistance` (mesh units);
    /// hit.found() is false when no triangle lies within it.
    ClosestPointHit query(const Eigen::Vector3d& p,
                          double maxDistance = std::numeric_limits<double>::infinity()) const;

    /// Like query(), but first tests triangle `hint` (e.g. the same triangle of a
    /// mesh with shared connectivity): a good hint bounds the search and makes it
    /// several times faster. `hint` < 0 is ignored.
    ClosestPointHit queryWithHint(const Eigen::Vector3d& p, int hint,
                                  double maxDistance = std::numeric_limits<double>::infinity()) const;

    /// Queries every row of `points` (#P x 3), in parallel on `threads` threads
    /// (0 = hardware concurrency).
    std::vector<ClosestPointHit> queryAll(const Eigen::MatrixX3d& points, int threads = 0) const;

    int numTriangles() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace wrinkle
