// FixedLagSmoother (track/fixed_lag.hpp): the publishing order and latency, the centred box,
// the bilateral weighting that keeps a fast, large change, untracked frames, bad options.
#include <gtest/gtest.h>

#include <vector>

#include "wrinkle/error.hpp"
#include "wrinkle/track/fixed_lag.hpp"

using namespace wrinkle;

namespace {

// Two triangles, two shapes: shape 0 moves vertex 0 along x, shape 1 moves vertex 3 along z.
Rig tinyRig() {
    Rig r;
    r.neutral.vertices.resize(4, 3);
    r.neutral.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
    r.neutral.triangles.resize(2, 3);
    r.neutral.triangles << 0, 1, 2, 1, 3, 2;
    r.neutral.units = "mm";
    r.names = {"a", "b"};
    r.deltas.assign(2, Eigen::MatrixX3d::Zero(4, 3));
    r.deltas[0](0, 0) = 2.0;
    r.deltas[1](3, 2) = -3.0;
    return r;
}

TrackResult result(const Rig& rig, double a, double b, bool tracked = true) {
    TrackResult r;
    r.weights = Eigen::Vector2d(a, b);
    r.vertices = rig.reconstruct(r.weights);
    r.tracked = tracked;
    r.pose.translation() = Eigen::Vector3d(a, b, 0);  // identifies the frame
    return r;
}

// Every result published, in order: pushes then flushes.
std::vector<TrackResult> runAll(FixedLagSmoother& s, const std::vector<TrackResult>& in, std::vector<int>* pushedAt = nullptr) {
    std::vector<TrackResult> out;
    TrackResult o;
    for (size_t i = 0; i < in.size(); ++i)
        if (s.push(in[i], o)) {
            out.push_back(o);
            if (pushedAt) pushedAt->push_back(static_cast<int>(i));
        }
    while (s.flush(o)) out.push_back(o);
    return out;
}

}  // namespace

TEST(FixedLagSmoother, PublishesEachFrameLagFramesLateInOrder) {
    const Rig rig = tinyRig();
    std::vector<TrackResult> in;
    for (int i = 0; i < 7; ++i) in.push_back(result(rig, 0.1 * i, 0.0));
    FixedLagOptions o;
    o.lagFrames = 2;
    o.weightSigma = 0;  // a box
    FixedLagSmoother s(o);
    std::vector<int> at;
    const auto out = runAll(s, in, &at);
    ASSERT_EQ(out.size(), in.size());
    ASSERT_EQ(at.size(), in.size() - 2);
    for (size_t k = 0; k < at.size(); ++k) {
        EXPECT_EQ(at[k], static_cast<int>(k) + 2);  // frame k when k + 2 arrives
    }
    for (size_t i = 0; i < out.size(); ++i) {  // each frame's own pose
        EXPECT_DOUBLE_EQ(out[i].pose.translation().x(), in[i].pose.translation().x());
    }
    // A linear ramp is unchanged by a centred box inside the sequence; the ends see a cut window.
    for (size_t i = 2; i + 2 < out.size(); ++i) {
        EXPECT_NEAR(out[i].weights[0], in[i].weights[0], 1e-12);
    }
    EXPECT_NEAR(out[0].weights[0], 0.1, 1e-12);  // frames 0..2
    // Lag 0 passes every result through at once.
    FixedLagSmoother p(FixedLagOptions{0, 0.0});
    TrackResult r;
    ASSERT_TRUE(p.push(in[3], r));
    EXPECT_EQ(r.weights, in[3].weights);
    EXPECT_FALSE(p.flush(r));
}

TEST(FixedLagSmoother, ABoxAveragesWeightsAndVerticesOverTheCentredWindow) {
    const Rig rig = tinyRig();
    // Shape b: 0.3 +- 0.05 alternating (noise); a: 0.5.
    std::vector<TrackResult> in;
    for (int i = 0; i < 9; ++i) in.push_back(result(rig, 0.5, 0.3 + (i % 2 ? 0.05 : -0.05)));
    FixedLagSmoother s(FixedLagOptions{1, 0.0});
    const auto out = runAll(s, in);
    ASSERT_EQ(out.size(), in.size());
    for (size_t i = 1; i + 1 < out.size(); ++i) {
        const double want = (in[i - 1].weights[1] + in[i].weights[1] + in[i + 1].weights[1]) / 3;
        EXPECT_NEAR(out[i].weights[1], want, 1e-12) << i;
        EXPECT_LT(std::abs(out[i].weights[1] - 0.3), 0.02) << i;
        EXPECT_TRUE(out[i].vertices.isApprox(rig.reconstruct(out[i].weights), 1e-12)) << i;
    }
}

TEST(FixedLagSmoother, TheBilateralWeightingKeepsAJumpAndAveragesTheNoise) {
    const Rig rig = tinyRig();
    // Shape a jumps 0 -> 0.9 at frame 5 (a blink); shape b is 0.4 with +-0.02 noise.
    std::vector<TrackResult> in;
    for (int i = 0; i < 10; ++i) in.push_back(result(rig, i < 5 ? 0.0 : 0.9, 0.4 + (i % 2 ? 0.02 : -0.02)));
    FixedLagOptions o;
    o.lagFrames = 2;
    o.weightSigma = 0.05;
    FixedLagSmoother s(o, &rig);
    const auto out = runAll(s, in);
    ASSERT_EQ(out.size(), in.size());
    for (size_t i = 0; i < out.size(); ++i) {
        EXPECT_NEAR(out[i].weights[0], in[i].weights[0], 1e-6) << i;  // the jump is not blurred
        if (i >= 2 && i + 2 < out.size()) {
            EXPECT_LT(std::abs(out[i].weights[1] - 0.4), 0.012) << i;  // noise averaged
        }
        EXPECT_TRUE(out[i].vertices.isApprox(rig.reconstruct(out[i].weights), 1e-6)) << i;  // rebuilt from the weights
    }
    // A plain box blurs the jump.
    FixedLagSmoother box(FixedLagOptions{2, 0.0});
    const auto blurred = runAll(box, in);
    EXPECT_GT(std::abs(blurred[4].weights[0] - in[4].weights[0]), 0.3);
}

TEST(FixedLagSmoother, UntrackedFramesAreHeldAndLeftOutOfTheAverages) {
    const Rig rig = tinyRig();
    std::vector<TrackResult> in = {result(rig, 0.2, 0), result(rig, 0.2, 0), result(rig, 0.9, 0.9, false),
                                   result(rig, 0.2, 0), result(rig, 0.2, 0)};
    FixedLagSmoother s(FixedLagOptions{1, 0.0});
    const auto out = runAll(s, in);
    ASSERT_EQ(out.size(), in.size());
    EXPECT_FALSE(out[2].tracked);
    EXPECT_EQ(out[2].weights, in[2].weights);  // held as the tracker gave it
    for (int i : {1, 3}) {
        EXPECT_NEAR(out[i].weights[0], 0.2, 1e-12) << i;
    }
    // reset() forgets the window: the next push starts over.
    s.reset();
    TrackResult r;
    EXPECT_FALSE(s.push(in[0], r));
    EXPECT_TRUE(s.push(in[1], r));
}

TEST(FixedLagSmoother, BadOptionsThrow) {
    EXPECT_THROW(FixedLagSmoother(FixedLagOptions{-1, 0.0}), InvalidInputError);
    EXPECT_THROW(FixedLagSmoother(FixedLagOptions{2, -0.1}), InvalidInputError);
}
