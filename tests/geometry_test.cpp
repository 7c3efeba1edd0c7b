// Tests of the geometry module: closest point (against brute force), UV
// rasterization (against the analytic UV map), Laplacian smoothing, subdivision.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <random>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/rigid_align.hpp"
#include "wrinkle/geometry/closest_point.hpp"
#include "wrinkle/geometry/laplacian_smoothing.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"
#include "wrinkle/geometry/subdivision.hpp"
#include "wrinkle/geometry/uv_raster.hpp"

using namespace wrinkle;

namespace {
// nx x ny vertex grid over [0, sx] x [0, sy] with z = f(x, y) and UVs (x / sx, y / sy).
template <class F>
FaceMesh grid(int nx, int ny, double sx, double sy, F f) {
    FaceMesh m;
    m.units = "mm";
    m.vertices.resize(nx * ny, 3);
    m.uvs.resize(nx * ny, 2);
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const double x = sx * i / (nx - 1), y = sy * j / (ny - 1);
            m.vertices.row(j * nx + i) << x, y, f(x, y);
            m.uvs.row(j * nx + i) << x / sx, y / sy;
        }
    m.triangles.resize(2 * (nx - 1) * (ny - 1), 3);
    int t = 0;
    for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
            m.triangles.row(t++) << a, b, d;
            m.triangles.row(t++) << a, d, c;
        }
    m.uvTriangles = m.triangles;
    return m;
}
FaceMesh wavy(int n = 20) {
    return grid(n, n, 10, 10, [](double x, double y) { return std::sin(x) * std::cos(0.7 * y); });
}
}  // namespace

TEST(ClosestPoint, TriangleRegionsAndBarycentrics) {
    const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    Eigen::Vector3d w;
    EXPECT_TRUE(closestPointOnTriangle({0.2, 0.3, 5}, a, b, c, &w).isApprox(Eigen::Vector3d(0.2, 0.3, 0)));
    EXPECT_NEAR(w[1], 0.2, 1e-12);
    EXPECT_NEAR(w[2], 0.3, 1e-12);
    EXPECT_TRUE(closestPointOnTriangle({-1, -1, 0}, a, b, c, &w).isApprox(a));
    EXPECT_TRUE(closestPointOnTriangle({2, 2, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
    EXPECT_TRUE(closestPointOnTriangle({0.5, -3, 1}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0, 0)));
    // Degenerate (collinear) triangle: closest point on its longest edge.
    const Eigen::Vector3d q = closestPointOnTriangle({0.5, 1, 0}, a, b, Eigen::Vector3d(2, 0, 0), &w);
    EXPECT_NEAR(q.x(), 0.5, 1e-12);
    EXPECT_NEAR(q.y(), 0.0, 1e-12);
}

TEST(ClosestPoint, BvhMatchesBruteForce) {
    const FaceMesh m = wavy(25);
    const MeshClosestPoint tree(m.vertices, m.triangles);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-2, 12), Z(-3, 3);
    Eigen::MatrixX3d P(300, 3);
    for (int i = 0; i < P.rows(); ++i) P.row(i) << U(rng), U(rng), Z(rng);
    const auto hits = tree.queryAll(P, 2);
    for (int i = 0; i < P.rows(); ++i) {
        double best = 1e300;
        for (int f = 0; f < m.numTriangles(); ++f) {
            const Eigen::Vector3d q = closestPointOnTriangle(P.row(i).transpose(), m.vertices.row(m.triangles(f, 0)),
                                                             m.vertices.row(m.triangles(f, 1)),
                                                             m.vertices.row(m.triangles(f, 2)));
            best = std::min(best, (q - P.row(i).transpose()).norm());
        }
        ASSERT_TRUE(hits[i].found());
        EXPECT_NEAR(hits[i].distance, best, 1e-9) << "query " << i;
        // The barycentrics reproduce the point.
        Eigen::Vector3d r = Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k) r += hits[i].barycentric[k] * m.vertices.row(m.triangles(hits[i].triangle, k)).transpose();
        EXPECT_LT((r - hits[i].point).norm(), 1e-9);
        // A hint never changes the answer.
        EXPECT_NEAR(tree.queryWithHint(P.row(i).transpose(), (i * 7) % m.numTriangles()).distance, best, 1e-9);
    }
    EXPECT_FALSE(tree.query(Eigen::Vector3d(100, 100, 100), 1.0).found());
    EXPECT_THROW(MeshClosestPoint(Eigen::MatrixX3d(0, 3), Eigen::MatrixX3i(0, 3)), InvalidInputError);
}

TEST(UvRaster, CoversTheUvSquareAndInterpolatesExactly) {
    const FaceMesh m = wavy(9);
    const UvRaster r = rasterizeUv(m, 64, 48);
    EXPECT_EQ(r.coveredTexels(), 64 * 48);  // the grid's UVs cover [0,1]^2: no cracks along shared edges
    for (int y = 0; y < 48; y += 5)
        for (int x = 0; x < 64; x += 3) {
            // Interpolated UV (as a 3-vector field) equals the texel centre's UV.
            Eigen::MatrixX3d uv3(m.numVertices(), 3);
            uv3.leftCols(2) = m.uvs;
            uv3.col(2).setZero();
            const Eigen::Vector3d q = r.interpolate(m.triangles, uv3, x, y);
            const Eigen::Vector2d c = texelToUv(x, y, 64, 48);
            EXPECT_NEAR(q.x(), c.x(), 1e-6);
            EXPECT_NEAR(q.y(), c.y(), 1e-6);
        }
    // Only the lower half of the UV square (v < 0.5) is covered: the upper rows (v > 0.5) are invalid.
    FaceMesh half = m;
    half.uvs.col(1) *= 0.5;
    const UvRaster rh = rasterizeUv(half, 32, 32);
    EXPECT_FALSE(rh.valid(10, 5));   // row 5 is near v = 1
    EXPECT_TRUE(rh.valid(10, 25));   // row 25 is near v = 0.2
    EXPECT_EQ(rh.coveredTexels(), 32 * 16);
    FaceMesh noUv = m;
    noUv.uvs.resize(0, 2);
    noUv.uvTriangles.resize(0, 3);
    EXPECT_THROW(rasterizeUv(noUv, 8, 8), InvalidInputError);
    EXPECT_THROW(rasterizeUv(m, 0, 8), InvalidInputError);
}

TEST(LaplacianSmoothing, FlattensNoiseKeepsPlanesAndRespectsWeights) {
    FaceMesh plane = grid(15, 15, 14, 14, [](double, double) { return 0.0; });
    std::mt19937 rng(1);
    std::normal_distribution<double> N(0, 0.1);
    FaceMesh noisy = plane;
    const auto boundary = boundaryVertices(plane.triangles, plane.numVertices());
    for (int i = 0; i < noisy.numVertices(); ++i)
        if (!boundary[i]) noisy.vertices(i, 2) += N(rng);
    for (auto w : {LaplacianWeights::Uniform, LaplacianWeights::Cotangent}) {
        LaplacianSmoothOptions o;
        o.weights = w;
        o.iterations = 50;
        // A plane stays a plane (z stays 0 exactly).
        EXPECT_LT(smoothPositions(plane.vertices, plane.triangles, o).col(2).cwiseAbs().maxCoeff(), 1e-12);
        const Eigen::MatrixX3d s = smoothPositions(noisy.vertices, noisy.triangles, o);
        EXPECT_LT(s.col(2).norm(), 0.2 * noisy.vertices.col(2).norm());
    }
    // Weight 0 keeps vertices in place; weights restrict the smoothing to the mask.
    std::vector<bool> mask(plane.numVertices(), false);
    for (int i = 0; i < plane.numVertices(); ++i) mask[i] = plane.vertices(i, 0) < 5;
    const Eigen::VectorXd w = featherWeights(plane.triangles, plane.numVertices(), mask, 2);
    LaplacianSmoothOptions o;
    o.iterations = 20;
    const auto res = laplacianSmooth(noisy.vertices, noisy.triangles, noisy.vertices, o, w);
    for (int i = 0; i < plane.numVertices(); ++i)
        if (w[i] == 0) {
            EXPECT_EQ(res.values(i, 2), noisy.vertices(i, 2));
        }
    EXPECT_GT(res.maxChange, 0.0);
    EXPECT_THROW(laplacianSmooth(noisy.vertices, noisy.triangles, Eigen::MatrixXd(3, 3), o), InvalidInputError);
}

TEST(Subdivision, MidpointKeepsSurfaceUvsAndVertexOrder) {
    const FaceMesh m = wavy(6);
    const auto r = subdivide(m);
    // V + E vertices, 4F triangles; originals first and unchanged.
    const int edges = static_cast<int>(m.numVertices() + m.numTriangles() - 1);  // Euler for a disc: V - E + F = 1
    EXPECT_EQ(r.mesh.numVertices(), m.numVertices() + edges);
    EXPECT_EQ(r.mesh.numTriangles(), 4 * m.numTriangles());
    EXPECT_TRUE(r.mesh.vertices.topRows(m.numVertices()).isApprox(m.vertices));
    EXPECT_EQ(r.addedVertices, edges);
    ASSERT_TRUE(r.mesh.hasUvs());
    // Every new vertex is the midpoint of its parents, and its UV the midpoint of theirs (grid UV = xy / 10).
    for (int v = m.numVertices(); v < r.mesh.numVertices(); ++v) {
        const int a = r.edgeParents(v, 0), b = r.edgeParents(v, 1);
        EXPECT_TRUE(r.mesh.vertices.row(v).isApprox(0.5 * (m.vertices.row(a) + m.vertices.row(b))));
    }
    for (int f = 0; f < r.mesh.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k) {
            const Eigen::RowVector3d p = r.mesh.vertices.row(r.mesh.triangles(f, k));
            const Eigen::RowVector2d uv = r.mesh.uvs.row(r.mesh.uvTriangles(f, k));
            EXPECT_NEAR(uv.x(), p.x() / 10, 1e-12);
            EXPECT_NEAR(uv.y(), p.y() / 10, 1e-12);
        }
    // Total area is unchanged (same surface, consistent orientation).
    auto area = [](const FaceMesh& q) {
        Eigen::Vector3d s = Eigen::Vector3d::Zero();
        for (int f = 0; f < q.numTriangles(); ++f) {
            const Eigen::Vector3d a = q.vertices.row(q.triangles(f, 0)), b = q.vertices.row(q.triangles(f, 1)),
                                  c = q.vertices.row(q.triangles(f, 2));
            s += (b - a).cross(c - a);
        }
        return s;
    };
    EXPECT_TRUE(area(r.mesh).isApprox(area(m), 1e-12));
}

TEST(Subdivision, MaskedIsConformingAndLoopSmooths) {
    const FaceMesh m = wavy(8);
    std::vector<bool> mask(m.numTriangles(), false);
    for (int f = 0; f < m.numTriangles(); ++f) mask[f] = m.vertices(m.triangles(f, 0), 0) < 4;
    SubdivisionOptions o;
    o.iterations = 2;
    const auto r = subdivide(m, o, mask);
    // Conforming: every interior edge is used by exactly two triangles with opposite orientation,
    // so the boundary edge count is the original boundary refined, and no T-junction exists.
    std::map<std::pair<int, int>, int> directed;
    for (int f = 0; f < r.mesh.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k) ++directed[{r.mesh.triangles(f, k), r.mesh.triangles(f, (k + 1) % 3)}];
    int boundary = 0;
    for (const auto& [e, n] : directed) {
        EXPECT_EQ(n, 1);
        if (!directed.count({e.second, e.first})) ++boundary;
    }
    const auto nbOrig = boundaryVertices(m.triangles, m.numVertices());
    int origBoundary = 0;
    for (bool b : nbOrig) origBoundary += b;
    EXPECT_GT(boundary, origBoundary);  // the masked side's boundary got split
    EXPECT_GT(r.addedVertices, 0);
    EXPECT_LT(r.mesh.numTriangles(), 16 * m.numTriangles());
    for (int f = 0; f < r.mesh.numTriangles(); ++f) EXPECT_GE(r.parentFace[f], 0);
    // Loop on a plane stays planar; on a wavy sheet it moves original vertices.
    FaceMesh plane = grid(5, 5, 4, 4, [](double, double) { return 1.0; });
    SubdivisionOptions lo;
    lo.scheme = SubdivisionScheme::Loop;
    const auto lp = subdivide(plane, lo);
    EXPECT_LT((lp.mesh.vertices.col(2).array() - 1.0).abs().maxCoeff(), 1e-12);
    EXPECT_GT((subdivide(m, lo).mesh.vertices.topRows(m.numVertices()) - m.vertices).norm(), 1e-3);
    EXPECT_THROW(subdivide(m, lo, mask), InvalidInputError);
    EXPECT_THROW(subdivide(m, o, std::vector<bool>(3, true)), InvalidInputError);
}

TEST(RigidAlign, RecoversAKnownMotionAndNeverReflects) {
    Eigen::MatrixX3d A = Eigen::MatrixX3d::Random(40, 3);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -1.0, 0.4).normalized()).toRotationMatrix();
    const Eigen::RowVector3d t(0.3, -2.0, 5.0);
    const Eigen::MatrixX3d B = (A * R.transpose()).rowwise() + t;
    const Eigen::Isometry3d T = rigidAlign(A, B);
    EXPECT_LT((T.linear() - R).norm(), 1e-9);
    EXPECT_LT((T.translation() - t.transpose()).norm(), 1e-9);
    // A mirrored copy has no rotation that fits exactly: the answer stays a rotation.
    Eigen::MatrixX3d M = A;
    M.col(0) *= -1.0;
    EXPECT_NEAR(rigidAlign(A, M).linear().determinant(), 1.0, 1e-9);
}

TEST(MeshTopology, CountsBoundaryNonManifoldEdgesBowTiesDuplicatesAndIsolated) {
    // closed tetrahedron
    Eigen::MatrixX3i tet(4, 3);
    tet << 0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3;
    MeshTopology t = meshTopology(tet, 4);
    EXPECT_TRUE(t.manifold());
    EXPECT_EQ(t.boundaryEdges, 0);
    EXPECT_EQ(t.report(), "closed manifold");
    // a quad of two triangles: 4 boundary edges, manifold
    Eigen::MatrixX3i quad(2, 3);
    quad << 0, 1, 2, 0, 2, 3;
    t = meshTopology(quad, 4);
    EXPECT_TRUE(t.manifold());
    EXPECT_EQ(t.boundaryEdges, 4);
    // a fin: three triangles on edge (0, 1)
    Eigen::MatrixX3i fin(3, 3);
    fin << 0, 1, 2, 1, 0, 3, 0, 1, 4;
    t = meshTopology(fin, 5);
    EXPECT_FALSE(t.manifold());
    EXPECT_EQ(t.nonManifoldEdges, 1);
    EXPECT_EQ(t.nonManifoldVertices, 0);  // each end still has one fan
    EXPECT_EQ(t.boundaryEdges, 6);
    // a bow-tie: two triangles sharing vertex 0 only, plus an isolated vertex 5 and a duplicate
    Eigen::MatrixX3i bow(3, 3);
    bow << 0, 1, 2, 0, 3, 4, 2, 1, 0;
    t = meshTopology(bow, 6);
    EXPECT_EQ(t.nonManifoldVertices, 1);
    EXPECT_EQ(t.nonManifoldEdges, 0);
    EXPECT_EQ(t.duplicateTriangles, 1);
    EXPECT_EQ(t.isolatedVertices, 1);
    EXPECT_EQ(t.report(), "1 non-manifold vertex, 1 duplicate triangle, 1 isolated vertex, 3 boundary edges");
}

TEST(Subdivision, NonManifoldInputStaysConforming) {
    // a fin (three triangles on one edge) and a bow-tie vertex: both schemes split the
    // shared edge once, keep every face finite and the result as non-manifold as the input
    FaceMesh m;
    m.vertices.resize(7, 3);
    m.vertices << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0, 0.5, 0, 1, -1, 1, 0, -1, -1, 0;
    m.triangles.resize(4, 3);
    m.triangles << 0, 1, 2, 1, 0, 3, 0, 1, 4, 0, 5, 6;
    for (SubdivisionScheme s : {SubdivisionScheme::Midpoint, SubdivisionScheme::Loop}) {
        SubdivisionOptions o;
        o.scheme = s;
        const SubdivisionResult r = subdivide(m, o);
        ASSERT_EQ(r.mesh.triangles.rows(), 16);
        EXPECT_EQ(r.mesh.vertices.rows(), 7 + 10);  // 10 distinct edges, the fin's shared once
        EXPECT_TRUE(r.mesh.vertices.allFinite());
        const MeshTopology t = meshTopology(r.mesh.triangles, int(r.mesh.vertices.rows()));
        EXPECT_EQ(t.nonManifoldEdges, 2);           // the fin edge, now in two halves
        EXPECT_EQ(t.nonManifoldVertices, 1);        // the bow-tie
        EXPECT_EQ(t.duplicateTriangles, 0);
        if (s == SubdivisionScheme::Midpoint) {
            EXPECT_TRUE(r.mesh.vertices.topRows(7).isApprox(m.vertices)) << "midpoint moved an input vertex";
        }
    }
}
