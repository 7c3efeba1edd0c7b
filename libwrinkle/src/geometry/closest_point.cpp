#include "wrinkle/geometry/closest_point.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include "geometry/detail_parallel.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c, Eigen::Vector3d* bary) {
    // Voronoi-region classification (Ericson, Real-Time Collision Detection, 5.1.5).
    auto out = [&](double wa, double wb, double wc) {
        if (bary) *bary = Eigen::Vector3d(wa, wb, wc);
        return Eigen::Vector3d(wa * a + wb * b + wc * c);
    };
    const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return out(1, 0, 0);
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return out(0, 1, 0);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const double den = d1 - d3;
        const double v = den > 0 ? d1 / den : 0.0;
        return out(1 - v, v, 0);
    }
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return out(0, 0, 1);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const double den = d2 - d6;
        const double w = den > 0 ? d2 / den : 0.0;
        return out(1 - w, 0, w);
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const double den = (d4 - d3) + (d5 - d6);
        const double w = den > 0 ? (d4 - d3) / den : 0.0;
        return out(0, 1 - w, w);
    }
    const double sum = va + vb + vc;
    if (!(sum > 0)) {  // degenerate (zero-area) triangle: best of the three edges
        Eigen::Vector3d best = a, wb;
        double bestD = std::numeric_limits<double>::infinity();
        const std::array<std::array<int, 2>, 3> edges{{{0, 1}, {1, 2}, {0, 2}}};
        const std::array<const Eigen::Vector3d*, 3> pts{&a, &b, &c};
        for (const auto& e : edges) {
            const Eigen::Vector3d& s = *pts[e[0]];
            const Eigen::Vector3d d = *pts[e[1]] - s;
            const double len2 = d.squaredNorm();
            const double t = len2 > 0 ? std::clamp((p - s).dot(d) / len2, 0.0, 1.0) : 0.0;
            const Eigen::Vector3d q = s + t * d;
            if ((q - p).squaredNorm() < bestD) {
                bestD = (q - p).squaredNorm();
                best = q;
                wb = Eigen::Vector3d::Zero();
                wb[e[0]] = 1 - t;
                wb[e[1]] += t;
            }
        }
        if (bary) *bary = wb;
        return best;
    }
    const double v = vb / sum, w = vc / sum;
    return out(1 - v - w, v, w);
}

namespace {
struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1;  // children; -1 for leaves
    int first = 0, count = 0;   // range in the permuted triangle list (leaves)
};

double boxDistance2(const Node& n, const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = (n.lo - p).cwiseMax(p - n.hi).cwiseMax(0.0);
    return d.squaredNorm();
}
}  // namespace

struct MeshClosestPoint::Impl {
    Eigen::MatrixX3d V;
    Eigen::MatrixX3i F;
    std::vector<int> order;  // triangle ids, permuted so each leaf is a contiguous range
    std::vector<Node> nodes;

    int build(int first, int count, std::vector<Eigen::Vector3d>& centroids) {
        Node node;
        node.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
        node.hi = -node.lo;
        Eigen::Vector3d clo = node.lo, chi = node.hi;
        for (int i = first; i < first + count; ++i) {
            const int f = order[i];
            for (int k = 0; k < 3; ++k) {
                const Eigen::Vector3d v = V.row(F(f, k));
                node.lo = node.lo.cwiseMin(v);
                node.hi = node.hi.cwiseMax(v);
            }
            clo = clo.cwiseMin(centroids[f]);
            chi = chi.cwiseMax(centroids[f]);
        }
        const int id = static_cast<int>(nodes.size());
        nodes.push_back(node);
        if (count <= 4) {
            nodes[id].first = first;
            nodes[id].count = count;
            return id;
        }
        int axis = 0;
        (chi - clo).maxCoeff(&axis);
        const int mid = first + count / 2;
        std::nth_element(order.begin() + first, order.begin() + mid, order.begin() + first + count,
                         [&](int x, int y) { return centroids[x][axis] < centroids[y][axis]; });
        const int l = build(first, mid - first, centroids);
        const int r = build(mid, first + count - mid, centroids);
        nodes[id].left = l;
        nodes[id].right = r;
        return id;
    }

    void testTriangle(int f, const Eigen::Vector3d& p, ClosestPointHit& best, double& best2) const {
        Eigen::Vector3d bary;
        const Eigen::Vector3d q =
            closestPointOnTriangle(p, V.row(F(f, 0)), V.row(F(f, 1)), V.row(F(f, 2)), &bary);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best2) {
            best2 = d2;
            best.triangle = f;
            best.point = q;
            best.barycentric = bary;
        }
    }

    ClosestPointHit query(const Eigen::Vector3d& p, int hint, double maxDistance) const {
        ClosestPointHit best;
        double best2 = std::isfinite(maxDistance) ? maxDistance * maxDistance : std::numeric_limits<double>::infinity();
        if (hint >= 0 && hint < F.rows()) testTriangle(hint, p, best, best2);
        int stack[128];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& n = nodes[stack[--top]];
            if (boxDistance2(n, p) >= best2) continue;
            if (n.left < 0) {
                for (int i = n.first; i < n.first + n.count; ++i) testTriangle(order[i], p, best, best2);
                continue;
            }
            const double dl = boxDistance2(nodes[n.left], p), dr = boxDistance2(nodes[n.right], p);
            // Push the farther child first so the nearer one is searched first.
            if (dl < dr) {
                if (dr < best2) stack[top++] = n.right;
                if (dl < best2) stack[top++] = n.left;
            } else {
                if (dl < best2) stack[top++] = n.left;
                if (dr < best2) stack[top++] = n.right;
            }
        }
        if (best.found()) best.distance = std::sqrt(best2);
        return best;
    }
};

MeshClosestPoint::MeshClosestPoint(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles)
    : impl_(std::make_unique<Impl>()) {
    if (vertices.rows() == 0 || triangles.rows() == 0)
        throw InvalidInputError("closest point: the mesh is empty");
    if (triangles.minCoeff() < 0 || triangles.maxCoeff() >= vertices.rows())
        throw InvalidInputError("closest point: a triangle refers to a vertex out of range");
    impl_->V = vertices;
    impl_->F = triangles;
    const int nf = static_cast<int>(triangles.rows());
    std::vector<Eigen::Vector3d> centroids(nf);
    for (int f = 0; f < nf; ++f)
        centroids[f] = (vertices.row(triangles(f, 0)) + vertices.row(triangles(f, 1)) + vertices.row(triangles(f, 2))) / 3.0;
    impl_->order.resize(nf);
    std::iota(impl_->order.begin(), impl_->order.end(), 0);
    impl_->nodes.reserve(2 * nf / 2 + 8);
    impl_->build(0, nf, centroids);
}

MeshClosestPoint::~MeshClosestPoint() = default;
MeshClosestPoint::MeshClosestPoint(MeshClosestPoint&&) noexcept = default;
MeshClosestPoint& MeshClosestPoint::operator=(MeshClosestPoint&&) noexcept = default;

ClosestPointHit MeshClosestPoint::query(const Eigen::Vector3d& p, double maxDistance) const {
    return impl_->query(p, -1, maxDistance);
}

ClosestPointHit MeshClosestPoint::queryWithHint(const Eigen::Vector3d& p, int hint, double maxDistance) const {
    return impl_->query(p, hint, maxDistance);
}

std::vector<ClosestPointHit> MeshClosestPoint::queryAll(const Eigen::MatrixX3d& points, int threads) const {
    std::vector<ClosestPointHit> hits(points.rows());
    detail::parallelRanges(points.rows(), threads, [&](long long b, long long e) {
        for (long long i = b; i < e; ++i) hits[i] = impl_->query(points.row(i).transpose(), -1,
                                                                  std::numeric_limits<double>::infinity());
    });
    return hits;
}

int MeshClosestPoint::numTriangles() const { return static_cast<int>(impl_->F.rows()); }

}  // namespace wrinkle
