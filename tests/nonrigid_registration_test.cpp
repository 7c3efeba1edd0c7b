// Cluster-rigid non-rigid registration (paper 3.1 step 1) on the synthetic sheet:
// the registered neutral follows the expression but leaves the wrinkles out.
#include <gtest/gtest.h>

#include <set>

#include "synthetic_sheet.hpp"
#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/registration/nonrigid_registration.hpp"

using namespace wrinkle;

namespace {
double rms(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b) {
    return std::sqrt((a - b).rowwise().squaredNorm().mean());
}
}  // namespace

TEST(NonrigidRegistration, ClustersAreDeterministicAndCoverAllLabels) {
    const auto s = test::makeSyntheticSheet(0.5);
    const auto labels = clusterByNormalVariation(s.neutral.vertices, s.neutral.triangles, 20, 10.0);
    std::set<int> ids(labels.begin(), labels.end());
    EXPECT_EQ(static_cast<int>(ids.size()), 20);
    // Deterministic, labels in range.
    EXPECT_EQ(labels, clusterByNormalVariation(s.neutral.vertices, s.neutral.triangles, 20, 10.0));
    EXPECT_GE(*std::min_element(labels.begin(), labels.end()), 0);
}

TEST(NonrigidRegistration, FollowsTheExpressionButNotTheWrinkles) {
    const auto s = test::makeSyntheticSheet(0.25);
    NonrigidRegistrationOptions o;
    o.clusters = 48;
    const auto r = registerNonrigid(s.neutral, s.detail, o);
    const double expressionMotion = rms(s.neutral.vertices, s.expression.vertices);
    const double offExpression = rms(r.vertices, s.expression.vertices);
    const double wrinkleRms = rms(s.detail.vertices, s.expression.vertices);
    std::printf("%s\n  expression motion rms %.3f mm, registered vs smooth expression rms %.4f mm, wrinkle rms %.4f mm\n",
                r.report().c_str(), expressionMotion, offExpression, wrinkleRms);
    {
        const Eigen::MatrixX3d n = computeVertexNormals(s.expression.vertices, s.expression.triangles);
        double sIn = 0, sAll = 0, bias = 0; int nIn = 0;
        for (int i = 0; i < s.neutral.numVertices(); ++i) {
            const double x = s.neutral.vertices(i, 0), y = s.neutral.vertices(i, 1);
            const double e = (r.vertices.row(i) - s.expression.vertices.row(i)).dot(n.row(i));
            sAll += e * e;
            if (x > 6 && x < 54 && y > 6 && y < 34) { sIn += e * e; bias += e; ++nIn; }
        }
        const double normalRms = std::sqrt(sIn / nIn);
        std::printf("  offset along the normal: rms %.4f mm (all) %.4f mm (interior), interior bias %.4f mm; depth range %.3f mm\n",
                    std::sqrt(sAll / s.neutral.numVertices()), normalRms, bias / nIn, s.depthRange);
        // Leaves the wrinkles out: the registered surface stays on the smooth expression to within
        // 5 % of the wrinkle depth range along the normal (the direction heights are measured in).
        EXPECT_LT(normalRms, 0.05 * s.depthRange);
    }
    EXPECT_EQ(r.numClusters, 48);
    EXPECT_GT(expressionMotion, 3.0);
    // Follows the expression: within 3 % of the motion ...
    EXPECT_LT(offExpression, 0.03 * expressionMotion);
    // ... and does not follow the wrinkles: it stays closer to the smooth expression than the wrinkles are.
    EXPECT_LT(offExpression, 0.6 * wrinkleRms);
    EXPECT_LT(r.finalRms, r.initialRms);
    EXPECT_GT(r.iterations, 0);
}

TEST(NonrigidRegistration, ClosestPointModeAndLandmarks) {
    const auto s = test::makeSyntheticSheet(0.5);
    NonrigidRegistrationOptions o;
    o.clusters = 16;
    o.sharedConnectivity = false;
    o.initialRigid = true;
    std::vector<RegistrationLandmark> lm;
    for (int v : {0, 120, 5000, 9000, s.neutral.numVertices() - 1}) lm.push_back({v, s.expression.vertices.row(v).transpose()});
    const auto r = registerNonrigid(s.neutral, s.detail, o, lm);
    EXPECT_LT(rms(r.vertices, s.expression.vertices), 0.25 * rms(s.neutral.vertices, s.expression.vertices));
    for (const auto& l : lm) EXPECT_LT((r.vertices.row(l.vertex).transpose() - l.target).norm(), 1.0);
}

TEST(NonrigidRegistration, RejectsBadInput) {
    const auto s = test::makeSyntheticSheet(1.0);
    FaceMesh small = s.neutral;
    small.vertices.conservativeResize(10, 3);
    small.triangles.resize(1, 3);
    small.triangles << 0, 1, 2;
    small.uvTriangles = small.triangles;
    EXPECT_THROW(registerNonrigid(small, s.detail), InvalidInputError);  // vertex counts differ
    NonrigidRegistrationOptions o;
    o.clusters = 0;
    EXPECT_THROW(registerNonrigid(s.neutral, s.detail, o), InvalidInputError);
    EXPECT_THROW(registerNonrigid(s.neutral, s.detail, {}, {{-1, Eigen::Vector3d::Zero()}}), InvalidInputError);
    EXPECT_THROW(registerNonrigid(FaceMesh{}, s.detail), InvalidInputError);
}
