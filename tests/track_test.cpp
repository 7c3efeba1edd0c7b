// Tracker on rendered performances of the built-in face (ground truth known):
// accuracy with and without Kinect-like noise, dropped frames, face lost and
// re-acquired, bad rigs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "capture/detail_depth_normal.hpp"
#include "detail/projective_match.hpp"
#include "track/depth_noise_weight.hpp"
#include "track/gram.hpp"
#include "track/tracker_impl.hpp"
#include "track_sequence.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/track/tracker.hpp"

using namespace wrinkle;

namespace {

Rig smallFace() {
    FaceLabOptions o;
    o.columns = 81;
    o.rows = 67;
    return builtinFace(o);
}

test::TrackScore runPerformance(const Rig& rig, const test::PerformanceOptions& po, const TrackerOptions& to = {}) {
    test::Performance perf(rig, po);
    Tracker tracker(rig, to);
    test::TrackScore score;
    for (int i = 0; i < perf.size(); ++i) score.add(perf, i, tracker.track(perf.frame(i)), true);
    score.finish();
    std::printf("%d frames: weight MAE %.4f, vertex %.3f mm, pose %.3f mm / %.3f deg, flagged %d\n", score.frames,
                score.weightMae, score.vertexMm, score.translationMm, score.rotationDeg, score.flagged);
    return score;
}

// Depth of the plane through c with normal n seen by the camera k, plus white noise of
// `noise` metres (seeded): the window tests' steady surface.
cv::Mat tiltedPlaneDepth(const Intrinsics& k, const Eigen::Vector3f& n, const Eigen::Vector3f& c, double noise,
                         unsigned seed) {
    cv::Mat d(k.height, k.width, CV_32FC1);
    std::mt19937 rng(seed);
    std::normal_distribution<float> N(0.f, 1.f);
    const detail::FastIntrinsics fk(k);
    for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
            const Eigen::Vector3f ray = fk.unproject(u, v, 1.f);  // depth where the ray meets the plane
            d.at<float>(v, u) = n.dot(c) / n.dot(ray) + static_cast<float>(noise) * N(rng);
        }
    return d;
}

}  // namespace

// The reconstruction's sums over the deltas' nonzero stretches (ColumnRuns::axpy, AVX2 where the
// CPU has it) equal the dense column sums bit for bit: the skipped entries are exact zeros, and each
// entry is a product and a sum rounded apart in ascending column order; odd stretch lengths
// exercise the vector tails.
TEST(TrackerReconstruction, StretchSumsEqualTheDenseSumsBitForBit) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const int rows = 301, cols = 7;
    Eigen::MatrixXf m = Eigen::MatrixXf::Zero(rows, cols);
    for (int i = 0; i < cols; ++i)
        for (int b = 0; b < 4; ++b) {  // stretches of 1-40 nonzeros with gaps, some closer than the merge gap
            const int start = std::uniform_int_distribution<int>(0, rows - 41)(rng), len = 1 + 13 * b % 40;
            for (int r = start; r < start + len; ++r) m(r, i) = u(rng);
        }
    track_detail::ColumnRuns runs;
    runs.build(m);
    Eigen::VectorXf neutral(rows);
    for (int r = 0; r < rows; ++r) neutral[r] = 0.5f + u(rng);
    for (int trial = 0; trial < 5; ++trial) {
        Eigen::VectorXf e = neutral, dense = neutral;
        for (int i = 0; i < cols; ++i) {
            const float a = u(rng);
            runs.axpy(i, a, m, e);
            for (int r = 0; r < rows; ++r) {
                const float p = a * m(r, i);
                dense[r] = dense[r] + p;
            }
        }
        for (int r = 0; r < rows; ++r) ASSERT_EQ(std::memcmp(&e[r], &dense[r], sizeof(float)), 0) << "row " << r;
    }
}

TEST(Tracker, NoiseFreePerformanceIsRecoveredClosely) {
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 45;
    po.noise = false;
    TrackerOptions to;
    to.smoothing.frames = 1;
    to.poseFilter.enabled = false;
    const auto s = runPerformance(rig, po, to);
    EXPECT_EQ(s.flagged, 0);
    // Measured 0.013 / 0.14 mm / 0.09 mm / 0.06 deg with the joint pose + weight step.
    // Alternating ICP and NNLS (jointIterations = 0) leaves 0.023 / 0.53 mm / 0.57 mm /
    // 0.52 deg: on the built-in face the sideways jaw / mouth shapes trade against
    // head motion, and the alternation stalls along that direction.
    EXPECT_LT(s.weightMae, 0.03);
    EXPECT_LT(s.vertexMm, 0.3);
    EXPECT_LT(s.translationMm, 0.3);
    EXPECT_LT(s.rotationDeg, 0.2);
    to.jointIterations = 0;
    const auto alt = runPerformance(rig, po, to);
    EXPECT_GT(alt.rotationDeg, 2 * s.rotationDeg);
}

TEST(Tracker, KinectNoisePerformanceWithFastTurn) {
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 90;
    const auto s = runPerformance(rig, po);
    // Measured 0.026 / 0.55 mm / 0.32 mm / 0.34 deg: the targets (0.05, 1 mm,
    // 1 mm, 0.5 deg) on a 90-frame sequence of the small built-in face.
    EXPECT_EQ(s.flagged, 0);
    EXPECT_LT(s.weightMae, 0.05);
    EXPECT_LT(s.vertexMm, 0.8);
    EXPECT_LT(s.translationMm, 0.6);
    EXPECT_LT(s.rotationDeg, 0.5);
}

TEST(Tracker, DroppedFramesAreFlaggedAndHeld) {
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 30;
    po.dropEvery = 7;
    test::Performance perf(rig, po);
    Tracker tracker(rig);
    TrackResult last;
    int flagged = 0;
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult r = tracker.track(perf.frame(i));
        if (i > 0 && i % 7 == 0) {
            ++flagged;
            EXPECT_FALSE(r.tracked);
            EXPECT_TRUE(r.status & kTrackNoDepth);
            EXPECT_TRUE(r.status & kTrackHeld);
            EXPECT_EQ(r.weights, last.weights);  // the last good state
            EXPECT_TRUE(r.pose.isApprox(last.pose));
        } else {
            EXPECT_TRUE(r.tracked) << i << ": " << r.report();
            last = r;
        }
    }
    EXPECT_EQ(flagged, 4);
}

TEST(Tracker, FaceLostAndReacquired) {
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 40;
    test::Performance perf(rig, po);
    Tracker tracker(rig);
    int reinit = 0;
    for (int i = 0; i < perf.size(); ++i) {
        Frame f = perf.frame(i);
        const bool gone = i >= 15 && i < 20;
        if (gone) f.depth.setTo(0);           // the face leaves the view
        if (i == 20) f.depth.setTo(0, f.depth > 0.69f);  // half a face: must not crash
        const TrackResult r = tracker.track(f);
        if (gone) {
            EXPECT_FALSE(r.tracked);
            EXPECT_TRUE(r.status & (kTrackNoFace | kTrackTooFewPixels)) << trackStatusString(r.status);
        }
        if (i > 20 && (r.status & kTrackInitialized)) ++reinit;
        if (i >= 30) {
            EXPECT_TRUE(r.tracked) << i << ": " << r.report();
            EXPECT_LT((r.pose.translation() - perf.pose(i).translation()).norm(), 0.003);
        }
    }
    EXPECT_LE(reinit, 2);
}

TEST(Tracker, RejectsUnusableRigs) {
    Rig rig = smallFace();
    rig.neutral.units = "unknown";
    EXPECT_THROW(Tracker{rig}, InvalidInputError);
    Rig none = smallFace();
    none.deltas.clear();
    none.names.clear();
    EXPECT_THROW(Tracker{none}, InvalidInputError);
    EXPECT_EQ(trackStatusString(kTrackNoFace | kTrackHeld), "no-face+held");
}

TEST(Tracker, RecoversAfterTwoSecondsOfCorruptFrames) {
    // 60 frames (2 s at 30 fps) of junk in the middle of a performance: zero depth,
    // NaN, +Inf, random depth, half the pixels NaN / random, and dropped frames.
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 110;
    po.fastTurnDeg = 0;
    test::Performance perf(rig, po);
    Tracker tracker(rig);
    cv::RNG rng(3);
    const int badBegin = 20, badEnd = 80;
    int firstGood = -1;
    test::TrackScore after;
    for (int i = 0; i < perf.size(); ++i) {
        Frame f = perf.frame(i);
        if (i >= badBegin && i < badEnd) {
            switch ((i / 10) % 6) {
            case 0: f.depth.setTo(0); break;
            case 1: f.depth.setTo(std::numeric_limits<float>::quiet_NaN()); break;
            case 2: f.depth.setTo(std::numeric_limits<float>::infinity()); break;
            case 3: rng.fill(f.depth, cv::RNG::UNIFORM, 0.3, 4.0); break;
            case 4: {
                cv::Mat junk(f.depth.size(), CV_32F), pick(f.depth.size(), CV_32F);
                rng.fill(junk, cv::RNG::UNIFORM, 0.3, 4.0);
                rng.fill(pick, cv::RNG::UNIFORM, 0.0, 1.0);
                junk.copyTo(f.depth, pick < 0.2f);
                f.depth.setTo(std::numeric_limits<float>::quiet_NaN(), pick > 0.5f);
                break;
            }
            default:
                f.depth.release();
                f.status = FrameStatus::kDropped;
                f.message = "dropped";
            }
        }
        TrackResult r;
        ASSERT_NO_THROW(r = tracker.track(f)) << i;
        ASSERT_TRUE(r.weights.allFinite()) << i;
        ASSERT_TRUE(r.pose.matrix().allFinite()) << i;
        if (i >= badBegin && i < badEnd && (i / 10) % 6 != 4) {
            EXPECT_FALSE(r.tracked) << i << ": " << r.report();  // junk is flagged, not tracked
        }
        if (i >= badEnd && firstGood < 0 && r.tracked) firstGood = i;
        if (i >= badEnd + 10) after.add(perf, i, r, true);
    }
    after.finish();
    std::printf("tracked again at frame %d (%d after the junk); last %d frames: weight MAE %.4f, pose %.3f mm / %.3f deg, "
                "flagged %d\n",
                firstGood, firstGood - badEnd, after.frames, after.weightMae, after.translationMm, after.rotationDeg,
                after.flagged);
    ASSERT_GE(firstGood, badEnd);
    EXPECT_LE(firstGood - badEnd, 3);  // within 3 frames of the first good one
    EXPECT_EQ(after.flagged, 0);
    EXPECT_LT(after.translationMm, 3.0);
    EXPECT_LT(after.rotationDeg, 2.0);
    EXPECT_LT(after.weightMae, 0.12);
}

TEST(Tracker, SparsityCapFreesShapesThatMoveFewSamples) {
    // eyeBlinkLeft moves the lid 4 mm but only 0.11 mm rms along the normals: the
    // default L1 (0.02 mm^2) holds it down while the shapes around it co-activate;
    // capped at a weight threshold of 0.02 it is tracked more closely.
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 40;
    po.fastTurnDeg = 0;
    po.noise = false;
    po.shapes = {rig.find("eyeBlinkLeft"), rig.find("smile"), rig.find("browRaiser")};
    ASSERT_GE(po.shapes[0], 0);
    auto blinkError = [&](const TrackerOptions& to) {
        test::Performance perf(rig, po);
        Tracker tracker(rig, to);
        double e = 0;
        for (int i = 0; i < perf.size(); ++i) {
            const TrackResult r = tracker.track(perf.frame(i));
            if (i >= 5) e += std::abs(r.weights[po.shapes[0]] - perf.weights(i)[po.shapes[0]]);
        }
        return e / (perf.size() - 5);
    };
    TrackerOptions plain, capped;
    capped.sparsityCap = 0.02;
    const double ep = blinkError(plain), ec = blinkError(capped);
    std::printf("eyeBlinkLeft weight error: L1 %.4f, capped L1 %.4f\n", ep, ec);
    // Measured 0.097 -> 0.088 (no L1 at all: 0.077); the ridge and temporal terms hold
    // the rest. On ICT lids and lips the gain is larger (track_bench --real).
    EXPECT_LT(ec, 0.95 * ep);
}

TEST(Tracker, FitSamplesFaceTheCamera) {
    // A "whole head": the small face plus a plate of as many vertices behind it (normals -z), as
    // on ICT-FaceKit where 46 % of the vertices face away from a frontal camera. With
    // sampleMinNormalZ -0.5 (default) the fit samples come from the face only, so the
    // same sample count finds about twice the depth correspondences.
    const Rig face = smallFace();
    Rig head = face;
    const int V = face.numVertices(), F = face.neutral.numTriangles();
    const double zBack = face.neutral.vertices.col(2).minCoeff();
    head.neutral.vertices.conservativeResize(2 * V, 3);
    head.neutral.triangles.conservativeResize(2 * F, 3);
    for (int v = 0; v < V; ++v) {
        // A flat back plate just behind the face (hidden from the camera), half its size.
        head.neutral.vertices.row(V + v) = 0.5 * face.neutral.vertices.row(v);
        head.neutral.vertices(V + v, 2) = zBack - 1e-3 * face.neutral.vertices(v, 2);
    }
    for (int f = 0; f < F; ++f)
        head.neutral.triangles.row(F + f) << V + face.neutral.triangles(f, 0), V + face.neutral.triangles(f, 2),
            V + face.neutral.triangles(f, 1);
    head.neutral.uvs.resize(0, 2);
    head.neutral.uvTriangles.resize(0, 3);
    head.neutral.normals = computeVertexNormals(head.neutral.vertices, head.neutral.triangles);
    for (auto& d : head.deltas) {
        d.conservativeResize(2 * V, 3);
        d.bottomRows(V).setZero();
    }
    test::PerformanceOptions po;
    po.frames = 4;
    po.noise = false;
    po.fastTurnDeg = 0;
    test::Performance perf(head, po);
    auto correspondences = [&](double minZ) {
        TrackerOptions to;
        to.samples = 600;
        to.sampleMinNormalZ = minZ;
        to.minInlierFraction = 0.1;  // half of the all-vertex samples face away: let both track
        Tracker tracker(head, to);
        TrackResult r;
        for (int i = 0; i < perf.size(); ++i) r = tracker.track(perf.frame(i));
        EXPECT_TRUE(r.tracked);
        return r.fitCorrespondences;
    };
    const int front = correspondences(-0.5), all = correspondences(-2.0);
    std::printf("fit correspondences of 600 samples: camera-facing %d, all vertices %d\n", front, all);
    EXPECT_GT(front, 1.6 * all);
    EXPECT_LE(front, 600);
}

TEST(Tracker, HoleEdgeTargetIsTheFarEdgeOfAnOpening) {
    // A 60-row column of valid depth (0.7 m) with a 10-row hole (rows 20-29), as a mouth
    // opening: from a lower-lip vertex on the upper lip (row 17, skin side down) the
    // target is the edge below the hole; from an upper lid inside it (row 24, skin side
    // up) the edge above it.
    cv::Mat depth(60, 8, CV_32FC1, cv::Scalar(0.7f));
    depth.rowRange(20, 30).setTo(0.0f);
    int len = 0;
    EXPECT_DOUBLE_EQ(track_detail::holeEdgeTarget(depth, 3, 17, +1, 0.7, 6, 40, 0.03, &len), 29.5);
    EXPECT_EQ(len, 10);
    EXPECT_DOUBLE_EQ(track_detail::holeEdgeTarget(depth, 3, 24, -1, 0.7, 6, 40, 0.03, &len), 19.5);
    EXPECT_EQ(len, 5);
    // Too far from the hole, a hole longer than maxPx, a far side at another depth (the
    // background past the chin), outside the image: no target.
    EXPECT_TRUE(std::isnan(track_detail::holeEdgeTarget(depth, 3, 10, +1, 0.7, 6, 40, 0.03)));
    EXPECT_TRUE(std::isnan(track_detail::holeEdgeTarget(depth, 3, 17, +1, 0.7, 6, 8, 0.03)));
    EXPECT_TRUE(std::isnan(track_detail::holeEdgeTarget(depth, 3, 17, +1, 0.8, 6, 40, 0.03)));
    EXPECT_TRUE(std::isnan(track_detail::holeEdgeTarget(depth, 3, 17, -1, 0.7, 6, 40, 0.03)));  // skin side has no hole
    EXPECT_TRUE(std::isnan(track_detail::holeEdgeTarget(depth, 9, 17, +1, 0.7, 6, 40, 0.03)));
    depth.rowRange(30, 60).setTo(0.0f);  // the hole runs off the image
    EXPECT_TRUE(std::isnan(track_detail::holeEdgeTarget(depth, 3, 17, +1, 0.7, 6, 100, 0.03)));
}

TEST(Tracker, WindowNormalIsSteadierOnNoisyDepth) {
    // A plane tilted 30 deg about the y axis at 0.7 m (Kinect-v1 intrinsics) with white
    // depth noise of 1.4 mm: the 1-pixel central-difference normal (the ICP's) is off by
    // tens of degrees (35), the 5x5 window's by well under half (13). Exact depth: both exact.
    const Intrinsics k;
    const Eigen::Vector3f nTrue = Eigen::Vector3f(std::sin(0.5236f), 0.f, -std::cos(0.5236f)).normalized();
    const Eigen::Vector3f c(0.f, 0.f, 0.7f);
    auto plane = [&](double noise) { return tiltedPlaneDepth(k, nTrue, c, noise, 5); };
    auto meanErrDeg = [&](const cv::Mat& d, int radius) {
        const detail::FastIntrinsics fk(k);
        double sum = 0;
        int cnt = 0;
        for (int v = 200; v < 280; v += 4)
            for (int u = 280; u < 360; u += 4) {
                Eigen::Vector3f n;
                const bool ok = radius < 2 ? detail::fastNormal(d, fk, u, v, d.at<float>(v, u), 0.02f, n)
                                           : track_detail::windowNormal(d, k, u, v, radius, 0.02f, n);
                EXPECT_TRUE(ok);
                if (!ok) continue;
                sum += std::acos(std::clamp(static_cast<double>(n.dot(nTrue)), -1.0, 1.0)) * 180 / M_PI;
                ++cnt;
            }
        return sum / std::max(1, cnt);
    };
    const cv::Mat exact = plane(0), noisy = plane(0.0014);
    EXPECT_LT(meanErrDeg(exact, 1), 0.5);
    EXPECT_LT(meanErrDeg(exact, 2), 0.5);
    const double e1 = meanErrDeg(noisy, 1), e2 = meanErrDeg(noisy, 2);
    std::printf("normal error on a noisy plane: 1-pixel %.1f deg, 5x5 window %.1f deg\n", e1, e2);
    EXPECT_GT(e1, 15.0);
    EXPECT_LT(e2, 0.5 * e1);
    // A hole among the 12 neighbours, or the window past the border: undefined.
    cv::Mat holed = exact.clone();
    holed.at<float>(240, 322) = 0.f;
    Eigen::Vector3f n;
    EXPECT_FALSE(track_detail::windowNormal(holed, k, 320, 240, 2, 0.02f, n));
    EXPECT_TRUE(track_detail::windowNormal(holed, k, 320, 240, 3, 0.02f, n));  // (322, 240) is not among radius 3's
    EXPECT_FALSE(track_detail::windowNormal(exact, k, 1, 240, 2, 0.02f, n));
}

TEST(Tracker, WindowDepthPointAveragesPixelNoiseOnThePlane) {
    // TrackerOptions::fitDepthRadiusPx: the 3x3 window's mean depth point. On an exact plane
    // tilted 30 deg it lies on the plane; with 1.4 mm white noise its distance to the plane is
    // about a third of the pixel's (9 pixels averaged); pixels across a 2 cm step are left out.
    const Intrinsics k;
    const Eigen::Vector3f nTrue = Eigen::Vector3f(std::sin(0.5236f), 0.f, -std::cos(0.5236f)).normalized();
    const Eigen::Vector3f c(0.f, 0.f, 0.7f);
    const detail::FastIntrinsics fk(k);
    auto plane = [&](double noise) { return tiltedPlaneDepth(k, nTrue, c, noise, 9); };
    auto rmsMm = [&](const cv::Mat& d, int radius) {
        double sum = 0;
        int cnt = 0;
        for (int v = 200; v < 280; v += 4)
            for (int u = 280; u < 360; u += 4) {
                Eigen::Vector3f q = fk.unproject(u, v, d.at<float>(v, u));
                if (radius > 0) {
                    EXPECT_TRUE(track_detail::windowDepthPoint(d, k, u, v, radius, 0.006f, q));
                }
                const double e = 1000.0 * nTrue.dot(q - c);
                sum += e * e, ++cnt;
            }
        return std::sqrt(sum / cnt);
    };
    const cv::Mat exact = plane(0), noisy = plane(0.0014);
    EXPECT_LT(rmsMm(exact, 1), 0.01);
    const double e0 = rmsMm(noisy, 0), e1 = rmsMm(noisy, 1);
    std::printf("distance to the plane: pixel %.2f mm, 3x3 window %.2f mm\n", e0, e1);
    EXPECT_GT(e0, 1.0);
    EXPECT_LT(e1, 0.5 * e0);
    // A step 2 cm nearer on the window's right column: left out by the 6 mm gate.
    cv::Mat step = exact.clone();
    for (int v = 239; v <= 241; ++v) step.at<float>(v, 321) -= 0.02f;
    Eigen::Vector3f q;
    ASSERT_TRUE(track_detail::windowDepthPoint(step, k, 320, 240, 1, 0.006f, q));
    EXPECT_LT(std::abs(1000.0 * nTrue.dot(q - c)), 0.01);
    ASSERT_TRUE(track_detail::windowDepthPoint(step, k, 320, 240, 1, 0.05f, q));  // a wide gate takes it in
    EXPECT_GT(std::abs(1000.0 * nTrue.dot(q - c)), 1.0);
    // An invalid centre or radius 0: false, q unchanged.
    cv::Mat holed = exact.clone();
    holed.at<float>(240, 320) = 0.f;
    const Eigen::Vector3f before = q;
    EXPECT_FALSE(track_detail::windowDepthPoint(holed, k, 320, 240, 1, 0.006f, q));
    EXPECT_FALSE(track_detail::windowDepthPoint(exact, k, 320, 240, 0, 0.006f, q));
    EXPECT_EQ(q, before);
}

TEST(Tracker, WeightFitLookupsWithTheCallersIntrinsicsAreTheSameBits) {
    // The weight fit takes each sample's pixel from projectiveMatch and passes its float
    // intrinsics to the window lookups (issue 19: no second projection, no two divisions per
    // call). Against the old path (the pixel projected again, the lookups from Intrinsics):
    // the same pixel, the same flags, the same floats, on a noisy plane with holes.
    const Intrinsics k;
    const Eigen::Vector3f nTrue = Eigen::Vector3f(std::sin(0.5236f), 0.f, -std::cos(0.5236f)).normalized();
    const Eigen::Vector3f c(0.f, 0.f, 0.7f);
    cv::Mat d = tiltedPlaneDepth(k, nTrue, c, 0.0014, 19);
    for (int v = 0; v < d.rows; v += 7) d.row(v).colRange(0, d.cols / 2).setTo(0.f);  // holes in half the rows
    const detail::FastIntrinsics fk(k);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> uu(-2.f, k.width + 2.f), vv(-2.f, k.height + 2.f), dz(-0.004f, 0.004f);
    int matched = 0, normals = 0, points = 0;
    for (int i = 0; i < 3000; ++i) {
        // A point within 4 mm of the plane along the ray of a random (sub)pixel, some off the image.
        const Eigen::Vector3f ray((uu(rng) - fk.cx) / fk.fx, (vv(rng) - fk.cy) / fk.fy, 1.f);
        const Eigen::Vector3f p = ray * (nTrue.dot(c) / nTrue.dot(ray) + dz(rng));
        Eigen::Vector3f q, m, q2, m2;
        Eigen::Vector2i px(-1, -1);
        const bool ok = detail::projectiveMatch(d, fk, p, 1e-4f, 0.02f, q, m, &px);
        ASSERT_EQ(ok, detail::projectiveMatch(d, fk, p, 1e-4f, 0.02f, q2, m2));
        if (!ok) continue;
        ++matched;
        ASSERT_EQ(q, q2);
        ASSERT_EQ(m, m2);
        const float iz = 1.f / p.z();
        ASSERT_EQ(px.x(), static_cast<int>(std::floor(fk.fx * p.x() * iz + fk.cx + 0.5f)));
        ASSERT_EQ(px.y(), static_cast<int>(std::floor(fk.fy * p.y() * iz + fk.cy + 0.5f)));
        for (int radius : {2, 3}) {
            Eigen::Vector3f a = m, b = m;
            const bool okA = track_detail::windowNormal(d, fk, px.x(), px.y(), radius, 0.02f, a);
            ASSERT_EQ(okA, track_detail::windowNormal(d, k, px.x(), px.y(), radius, 0.02f, b));
            ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * 3), 0);
            normals += okA;
        }
        for (int radius : {1, 2}) {
            Eigen::Vector3f a = q, b = q;
            const bool okA = track_detail::windowDepthPoint(d, fk, px.x(), px.y(), radius, 0.006f, a);
            ASSERT_EQ(okA, track_detail::windowDepthPoint(d, k, px.x(), px.y(), radius, 0.006f, b));
            ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * 3), 0);
            points += okA;
        }
    }
    // Enough of each outcome to mean something: matches, and window lookups that held.
    EXPECT_GT(matched, 500);
    EXPECT_GT(normals, 500);
    EXPECT_GT(points, 500);
}

TEST(Tracker, WindowDepthPointsTrackNoisyDepthCloser) {
    // The tracker with its depth rows on 3x3 windows (default) against one pixel per row, on a
    // Kinect-noise performance of the small built-in face: track_bench --accuracy-only
    // measured 0.494 -> 0.385 mm on the full one.
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 60;
    TrackerOptions to;
    ASSERT_EQ(to.fitDepthRadiusPx, 1);
    const auto win = runPerformance(rig, po, to);
    to.fitDepthRadiusPx = 0;
    const auto pix = runPerformance(rig, po, to);
    EXPECT_LT(win.vertexMm, 0.95 * pix.vertexMm);
    EXPECT_LT(win.weightMae, pix.weightMae);
}

TEST(Tracker, TemporalDepthAverageFeedsTheIcpNotTheWeightFit) {
    // The paper's k = 5 average smooths the rigid pose (paper 4.1); the weight fit reads the
    // raw frame (TrackerOptions::smoothedDepthForWeights false), where the average lags the
    // moving face. Seen in the residuals: the ICP's on the averaged depth is below that of
    // a tracker without the average, the weight fit's is not (it is above the residual of a
    // fit that reads the average too), and the mesh tracks closer than with the average in
    // the fit (track_bench --accuracy-only: built-in 0.385 mm with k = 5 in the fit).
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 60;
    const TrackerOptions split;
    ASSERT_EQ(split.smoothing.frames, 5);
    ASSERT_FALSE(split.smoothedDepthForWeights);
    TrackerOptions k1 = split, both = split;
    k1.smoothing.frames = 1;
    both.smoothedDepthForWeights = true;
    test::Performance perf(rig, po);
    Tracker ts(rig, split), t1(rig, k1), tb(rig, both);
    test::TrackScore ss, s1, sb;
    double icpS = 0, icp1 = 0, fitS = 0, fit1 = 0, fitB = 0;
    int n = 0;
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult rs = ts.track(perf.frame(i)), r1 = t1.track(perf.frame(i)), rb = tb.track(perf.frame(i));
        ss.add(perf, i, rs, true), s1.add(perf, i, r1, true), sb.add(perf, i, rb, true);
        if (i < 5 || !rs.tracked || !r1.tracked || !rb.tracked) continue;  // the average's warm-up
        icpS += rs.icp.rmse, icp1 += r1.icp.rmse;
        fitS += rs.fitRmse, fit1 += r1.fitRmse, fitB += rb.fitRmse;
        ++n;
    }
    ss.finish(), s1.finish(), sb.finish();
    ASSERT_GT(n, 40);
    std::printf("ICP rmse %.3f (k 5) / %.3f (k 1) mm; fit rmse %.3f (raw, k 5) / %.3f (k 1) / %.3f (averaged) mm; "
                "vertex %.3f / %.3f / %.3f mm\n",
                1e3 * icpS / n, 1e3 * icp1 / n, 1e3 * fitS / n, 1e3 * fit1 / n, 1e3 * fitB / n, ss.vertexMm, s1.vertexMm,
                sb.vertexMm);
    // Measured: ICP rmse 0.813 (k 5) / 0.873 (k 1) mm; fit rmse 0.408 (raw, k 5) / 0.408 (k 1) /
    // 0.382 (averaged) mm; vertex 0.236 / 0.241 / 0.500 mm.
    EXPECT_LT(icpS, 0.96 * icp1);
    EXPECT_NEAR(fitS, fit1, 0.02 * fit1);
    EXPECT_GT(fitS, 1.04 * fitB);
    EXPECT_LT(ss.vertexMm, 1.05 * s1.vertexMm);
    EXPECT_LT(ss.vertexMm, 0.7 * sb.vertexMm);
}

TEST(Tracker, DepthRowSigmaFollowsTheKinectModel) {
    // TrackerOptions::fitNoiseWeighting's model: Nguyen 2012 axial sigma (1.2 + 1.9 (z - 0.4)^2
    // mm facing the camera) with the quantization step 2.9 mm z^2 added in quadrature.
    using track_detail::depthRowSigmaMm;
    const float q07 = 2.9f * 0.49f;
    EXPECT_NEAR(depthRowSigmaMm(0.7f, 1.f, 1), std::sqrt(1.371f * 1.371f + q07 * q07 / 12.f), 1e-3f);
    EXPECT_GT(depthRowSigmaMm(1.0f, 1.f, 1), depthRowSigmaMm(0.7f, 1.f, 1) + 0.4f);
    // Grazing: theta 70 deg adds 0.1 / sqrt(0.7) * theta^2 / (pi/2 - theta)^2 = 1.46 mm.
    const float c70 = std::cos(70.f * static_cast<float>(M_PI) / 180.f);
    EXPECT_NEAR(depthRowSigmaMm(0.7f, c70, 1), std::sqrt(2.83f * 2.83f + q07 * q07 / 12.f), 0.02f);
    // Mode 2: what a point-to-plane residual sees (x cos theta); past 80 deg clamped.
    EXPECT_NEAR(depthRowSigmaMm(0.7f, c70, 2), c70 * depthRowSigmaMm(0.7f, c70, 1), 1e-4f);
    EXPECT_FLOAT_EQ(depthRowSigmaMm(0.7f, 0.01f, 1), depthRowSigmaMm(0.7f, std::cos(80.f * static_cast<float>(M_PI) / 180.f), 1));
}

TEST(Tracker, HoleRimLandmarksFacePartnersAcrossTheOpening) {
    const auto& rims = track_detail::holeRimLandmarks();
    EXPECT_EQ(rims.size(), 14u);
    for (const auto& a : rims) {
        const auto b = std::find_if(rims.begin(), rims.end(), [&](const auto& x) { return x.landmark == a.partner; });
        ASSERT_NE(b, rims.end()) << a.landmark;
        EXPECT_EQ(b->partner, a.landmark);
        EXPECT_EQ(b->skin, -a.skin);
    }
}

TEST(Tracker, HoleEdgeTermIsInertWithoutOpenings) {
    // The built-in face's rendered depth has no mouth or eye holes: the term finds no
    // edge and the weights are those of a tracker without it.
    const Rig rig = smallFace();
    ASSERT_EQ(rig.landmarkVertices.size(), 68u);
    test::PerformanceOptions po;
    po.frames = 12;
    po.noise = false;
    test::Performance perf(rig, po);
    TrackerOptions on, off;
    off.holeEdgeWeight = 0;
    ASSERT_GT(on.holeEdgeWeight, 0);
    Tracker a(rig, on), b(rig, off);
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult ra = a.track(perf.frame(i)), rb = b.track(perf.frame(i));
        EXPECT_EQ(ra.holeEdges, 0) << i;
        EXPECT_LT((ra.weights - rb.weights).cwiseAbs().maxCoeff(), 1e-9) << i;
    }
}

TEST(Tracker, GramKernelEqualsEigensRankUpdate) {
    // The weight fit's J^T J (track/gram.hpp): the AVX2 kernel (where the CPU has it) against
    // Eigen's symmetric rank update, the old path, on random rows. Sizes cover the chunk
    // (64 rows) and tile (16 x 4) edges and the tracker's 6 + 20 and 6 + 57 columns; the row
    // padding is NaN, so that a read past a row's last column would show.
    std::mt19937 rng(19);
    std::normal_distribution<float> nd;
    std::printf("gram kernel: %s\n", track_detail::gramUsesAvx2() ? "AVX2 + FMA" : "Eigen (no AVX2 on this CPU)");
    for (int rows : {0, 1, 7, 64, 65, 1400})
        for (int cols : {1, 5, 16, 26, 63, 70}) {
            const int stride = cols + 3;
            std::vector<float> a(static_cast<size_t>(rows) * stride + 8, std::numeric_limits<float>::quiet_NaN());
            for (int r = 0; r < rows; ++r)
                for (int c = 0; c < cols; ++c) a[static_cast<size_t>(r) * stride + c] = nd(rng) * (1 + c % 7);
            Eigen::MatrixXf g = Eigen::MatrixXf::Constant(cols, cols, 7.f), ref = g;
            track_detail::addGramLower(a.data(), rows, cols, stride, g);
            track_detail::addGramLowerEigen(a.data(), rows, cols, stride, ref);
            for (int b = 0; b < cols; ++b)
                for (int i = 0; i < cols; ++i) {
                    if (i < b) {  // upper triangle untouched
                        EXPECT_EQ(g(i, b), 7.f);
                        continue;
                    }
                    // Float sums of `rows` products: within a few ulps of |a_i| |a_b| per row.
                    const double scale = std::sqrt(std::max(0.0, double(ref(i, i)) - 7) * std::max(0.0, double(ref(b, b)) - 7));
                    ASSERT_TRUE(std::isfinite(g(i, b))) << rows << " x " << cols << " at " << i << ", " << b;
                    EXPECT_NEAR(g(i, b), ref(i, b), 1e-5 * scale + 1e-5) << rows << " x " << cols << " at " << i << ", " << b;
                }
        }
}

TEST(Tracker, DeltaRunsReconstructBitForBit) {
    // The reconstruction over the deltas' nonzero stretches (ColumnRuns) gives the dense sums
    // exactly: columns with long zero stretches, short gaps (merged) and an all-zero column.
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    const int rows = 3000, cols = 5;
    Eigen::MatrixXf m = Eigen::MatrixXf::Zero(rows, cols);
    for (int r = 100; r < 900; ++r) m(r, 0) = u(rng);
    for (int r = 0; r < rows; r += 37) m(r, 1) = u(rng);
    for (int r = 2000; r < rows; ++r) m(r, 2) = (r % 20 < 3) ? 0.f : u(rng);
    for (int r = 0; r < rows; ++r) m(r, 4) = u(rng);
    track_detail::ColumnRuns runs;
    runs.build(m);
    ASSERT_EQ(runs.runs.size(), static_cast<size_t>(cols));
    EXPECT_EQ(runs.runs[0].size(), 1u);
    EXPECT_EQ(runs.runs[0][0], std::make_pair(100, 900));
    EXPECT_TRUE(runs.runs[3].empty());
    EXPECT_EQ(runs.runs[4][0], std::make_pair(0, rows));
    Eigen::VectorXf base(rows);
    for (int r = 0; r < rows; ++r) base[r] = u(rng);
    Eigen::VectorXf dense = base, sparse = base;
    const float w[cols] = {0.3f, -1.7f, 0.01f, 2.f, 0.55f};
    for (int i = 0; i < cols; ++i) {
        dense.noalias() += w[i] * m.col(i);
        runs.axpy(i, w[i], m, sparse);
    }
    for (int r = 0; r < rows; ++r) ASSERT_EQ(dense[r], sparse[r]) << r;
}

TEST(Tracker, LidHoleRunIsTheLongestOpeningBoundedBySkin) {
    // Column 3: skin, a 1-pixel dropout at row 8, skin, the opening rows 12-16, skin.
    cv::Mat depth(30, 8, CV_32F, cv::Scalar(0.7f));
    depth.at<float>(8, 3) = 0;
    for (int y = 12; y <= 16; ++y) depth.at<float>(y, 3) = 0;
    int first = -1, last = -1;
    ASSERT_TRUE(track_detail::lidHoleRun(depth, 3, 5, 22, 0.7, 0.03, first, last));
    EXPECT_EQ(first, 12);
    EXPECT_EQ(last, 16);
    // The window must hold the opening with skin on both sides.
    EXPECT_FALSE(track_detail::lidHoleRun(depth, 3, 13, 22, 0.7, 0.03, first, last));
    EXPECT_FALSE(track_detail::lidHoleRun(depth, 3, 5, 16, 0.7, 0.03, first, last));
    // Skin far from the model's depth (the background) is no lid.
    EXPECT_FALSE(track_detail::lidHoleRun(depth, 3, 5, 22, 0.8, 0.03, first, last));
    // No opening in the column; outside the image.
    EXPECT_FALSE(track_detail::lidHoleRun(depth, 5, 5, 22, 0.7, 0.03, first, last));
    EXPECT_FALSE(track_detail::lidHoleRun(depth, 3, 5, 40, 0.7, 0.03, first, last));
}

namespace {
// A flat grid face (mm, z = 0, x left of the subject, y up) of 41 x 31 vertices 2 mm apart with
// two eye openings (the quads in columns 8-14 / 26-32, rows 18-20 left out) and 68 landmarks:
// the eyes' corners and lids around the openings, every other landmark at the centre.
Rig gridFaceWithEyes() {
    Rig rig;
    const int C = 41, Rr = 31;
    rig.neutral.vertices.resize(C * Rr, 3);
    for (int r = 0; r < Rr; ++r)
        for (int c = 0; c < C; ++c) rig.neutral.vertices.row(r * C + c) << 2.0 * (c - 20), 2.0 * (r - 15), 0.0;
    auto hole = [](int c, int r) { return r >= 18 && r < 20 && ((c >= 8 && c < 14) || (c >= 26 && c < 32)); };
    std::vector<Eigen::Vector3i> tris;
    for (int r = 0; r + 1 < Rr; ++r)
        for (int c = 0; c + 1 < C; ++c) {
            if (hole(c, r)) continue;
            const int a = r * C + c;
            tris.emplace_back(a, a + 1, a + C + 1);
            tris.emplace_back(a, a + C + 1, a + C);
        }
    rig.neutral.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (size_t t = 0; t < tris.size(); ++t) rig.neutral.triangles.row(static_cast<Eigen::Index>(t)) = tris[t].transpose();
    rig.neutral.units = "mm";
    auto at = [&](int c, int r) { return r * C + c; };
    rig.landmarkVertices.assign(68, at(20, 10));
    // iBUG order per eye: outer/inner corner, upper lid (2), corner, lower lid (2).
    const int eye[2][6][2] = {{{7, 19}, {10, 20}, {12, 20}, {15, 19}, {12, 18}, {10, 18}},
                              {{25, 19}, {28, 20}, {30, 20}, {33, 19}, {30, 18}, {28, 18}}};
    for (int e = 0; e < 2; ++e)
        for (int j = 0; j < 6; ++j) rig.landmarkVertices[36 + 6 * e + j] = at(eye[e][j][0], eye[e][j][1]);
    rig.names = {"lid"};
    rig.deltas.push_back(Eigen::MatrixX3d::Zero(C * Rr, 3));
    for (int r = 21; r < Rr; ++r)  // the one shape lowers the skin above the eyes (the upper lids) by 1 mm
        for (int c = 0; c < C; ++c) rig.deltas[0](at(c, r), 1) = -1.0;
    return rig;
}
}  // namespace

TEST(Tracker, LidContoursAreTheEyeOpeningsBands) {
    const Rig rig = gridFaceWithEyes();
    const auto lids = track_detail::buildLidContours(rig, 2);
    ASSERT_EQ(lids.size(), 2u);
    for (const auto& lid : lids) {
        ASSERT_GT(lid.upper.size(), 0);
        ASSERT_GT(lid.lower.size(), 0);
        // The upper band lies above the line through the corners (y = 8 mm here), the lower below.
        for (int j = 0; j < lid.upper.size(); ++j) EXPECT_GT(lid.upper.neutral(1, j), 8.0);
        for (int j = 0; j < lid.lower.size(); ++j) EXPECT_LE(lid.lower.neutral(1, j), 8.0);
        EXPECT_FALSE(lid.upperTriangles.empty());
        EXPECT_FALSE(lid.lowerTriangles.empty());
        EXPECT_EQ(lid.upperNeutral.size(), 3 * lid.upper.size());
        EXPECT_EQ(lid.lowerDeltas.rows(), 3 * lid.lower.size());
        // Only the shapes that move a band are packed: the one shape moves the upper lids only.
        EXPECT_EQ(lid.upperShapes, std::vector<int>{0});
        EXPECT_EQ(lid.upperDeltas.cols(), 1);
        EXPECT_TRUE(lid.lowerShapes.empty());
        EXPECT_EQ(lid.lowerDeltas.cols(), 0);
    }
    // Each band holds its lid landmarks (1 ring from the opening) and nothing of the other eye.
    auto holds = [&](const track_detail::LandmarkSet& set, int l) {
        const Eigen::Vector3d p = rig.neutral.vertices.row(rig.landmarkVertices[l]).transpose();
        for (int j = 0; j < set.size(); ++j)
            if ((set.neutral.col(j) - p).norm() == 0) return true;
        return false;
    };
    EXPECT_TRUE(holds(lids[0].upper, 37) && holds(lids[0].upper, 38) && holds(lids[0].lower, 40) && holds(lids[0].lower, 41));
    EXPECT_TRUE(holds(lids[1].upper, 43) && holds(lids[1].lower, 47));
    EXPECT_FALSE(holds(lids[0].upper, 43) || holds(lids[1].lower, 41));
    // Without 68 landmarks, or without an opening near the eyes, there is nothing.
    Rig none = rig;
    none.landmarkVertices.resize(10);
    EXPECT_TRUE(track_detail::buildLidContours(none, 2).empty());
    EXPECT_TRUE(track_detail::buildLidContours(smallFace(), 4).empty());
}

TEST(Tracker, LidContourTermIsInertWithoutEyeOpenings) {
    // The built-in face's mesh has no eye openings: the term has no lids and the weights are
    // those of a tracker without it.
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 8;
    po.noise = false;
    test::Performance perf(rig, po);
    TrackerOptions on, off;
    on.lidContourWeight = 0.02;
    Tracker a(rig, on), b(rig, off);
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult ra = a.track(perf.frame(i)), rb = b.track(perf.frame(i));
        EXPECT_EQ(ra.lidColumns, 0) << i;
        EXPECT_EQ((ra.weights - rb.weights).cwiseAbs().maxCoeff(), 0.0) << i;
    }
}
