// Tests of salient wrinkle region detection (paper section 3.2, issue 5).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "detect_facelab_cases.hpp"
#include "detect_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/detect/detection_score.hpp"
#include "wrinkle/detect/regions_io.hpp"
#include "wrinkle/detect/shading_edges.hpp"
#include "wrinkle/detect/wrinkle_regions.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/model/default_data.hpp"

using namespace wrinkle;

namespace {

// A flat grey image with one dark vertical groove (Gaussian, sigma 1 px) at column `x0`.
cv::Mat grooveImage(int x0, double depth = 60.0, double base = 150.0) {
    cv::Mat img(64, 64, CV_8UC3);
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const double v = base - depth * std::exp(-0.5 * (x - x0) * (x - x0));
            img.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(v));
        }
    return img;
}

}  // namespace

TEST(EdgePoints, GrooveFiresTheXRuleOnItsCentreColumnOnly) {
    EdgePointOptions o;
    o.smoothSigma = 0;
    o.epsilon = 0.02;
    const EdgePointResult r = detectEdgePoints(luminance(grooveImage(30)), o);
    // The gradients at x-1 and x+1 differ in sign only at the groove's centre.
    for (int y = 1; y < 63; ++y)
        for (int x = 0; x < 64; ++x) EXPECT_EQ(r.edges.at<uchar>(y, x), x == 30 ? 1 : 0) << x << "," << y;
    EXPECT_EQ(r.count, 62);  // rows 1..62 (the outermost rows and columns have no gradient)
    // A threshold above the groove's gradient difference finds nothing.
    o.epsilon = 1.0;
    EXPECT_EQ(detectEdgePoints(luminance(grooveImage(30)), o).count, 0);
}

TEST(EdgePoints, ScaleRelativeEpsilonFollowsExposure) {
    // Same groove and a shading ramp at half exposure: the fixed epsilon loses it, the relative one keeps it.
    auto make = [](double gain) {
        cv::Mat img(64, 64, CV_8UC3);
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                const double v = gain * (120.0 + 12.0 * std::sin(0.5 * x + 0.3 * y) - 40.0 * std::exp(-0.5 * (x - 30) * (x - 30) / 2.0));
                img.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(v));
            }
        return luminance(img);
    };
    EdgePointOptions fixed;
    fixed.epsilon = 0.05;
    EXPECT_GT(detectEdgePoints(make(1.0), fixed).count, 50);
    EXPECT_EQ(detectEdgePoints(make(0.5), fixed).count, 0);
    EdgePointOptions rel;  // default: scale-relative
    const EdgePointResult a = detectEdgePoints(make(1.0), rel), b = detectEdgePoints(make(0.5), rel);
    EXPECT_NEAR(b.epsilon / a.epsilon, 0.5, 0.1);
    EXPECT_GT(b.count, 50);
    EXPECT_NEAR(static_cast<double>(b.count) / a.count, 1.0, 0.1);
}

TEST(Lines, TraceAndClusterBy8Adjacency) {
    cv::Mat e = cv::Mat::zeros(50, 50, CV_8U);
    for (int i = 0; i < 20; ++i) e.at<uchar>(10, 5 + i) = 1;  // horizontal, 20 px
    for (int i = 0; i < 10; ++i) e.at<uchar>(20 + i, 40 + i) = 2;  // diagonal (8-connected), 10 px
    e.at<uchar>(13, 10) = 1;                                       // a dot 3 px below the first line
    const auto lines = traceLines(e);
    ASSERT_EQ(lines.size(), 3u);
    EXPECT_EQ(lines[0].length(), 20);
    EXPECT_NEAR(lines[0].orientationDeg, 0.0, 1e-6);
    EXPECT_NEAR(lines[0].extent, 20.0, 1e-6);
    EXPECT_EQ(lines[1].length(), 1);
    EXPECT_EQ(lines[2].length(), 10);
    EXPECT_NEAR(lines[2].orientationDeg, 45.0, 1e-6);
    // The dot joins the first line at distance 4, nothing joins the diagonal.
    const auto sets = clusterLines(lines, e.size(), 4.0);
    EXPECT_EQ(sets[0], sets[1]);
    EXPECT_NE(sets[0], sets[2]);
    const auto tight = clusterLines(lines, e.size(), 1.0);
    EXPECT_NE(tight[0], tight[1]);
}

TEST(Lines, ClusteringByDirection) {
    // A horizontal line and a vertical one starting 3 px below it (a forehead line
    // over a frown line): one set by adjacency alone, two with a 30 degree limit; a
    // parallel line 3 px below still joins.
    cv::Mat e = cv::Mat::zeros(60, 60, CV_8U);
    for (int i = 0; i < 30; ++i) e.at<uchar>(10, 10 + i) = 1;
    for (int i = 0; i < 20; ++i) e.at<uchar>(14 + i, 25) = 2;
    for (int i = 0; i < 30; ++i) e.at<uchar>(50, 10 + i) = 1;
    for (int i = 0; i < 30; ++i) e.at<uchar>(54, 12 + i) = 1;
    auto lines = traceLines(e);
    ASSERT_EQ(lines.size(), 4u);  // raster order: top line, vertical, the two lower lines
    EXPECT_NEAR(axialAngleDifference(lines[0].orientationDeg, lines[1].orientationDeg), 90.0, 1e-6);
    EXPECT_NEAR(axialAngleDifference(175.0, 5.0), 10.0, 1e-9);
    EXPECT_GT(lines[1].elongation, 10.0);
    const auto any = clusterLines(lines, e.size(), 4.0);
    EXPECT_EQ(any[0], any[1]);
    const auto parallel = clusterLines(lines, e.size(), 4.0, 30.0);
    EXPECT_NE(parallel[0], parallel[1]);
    EXPECT_EQ(parallel[2], parallel[3]);
    EXPECT_NE(parallel[0], parallel[2]);
}

TEST(Lines, CollinearFragmentsAreChained) {
    // A horizontal furrow broken into three 10 px pieces by 4 px gaps, a parallel
    // piece 6 px below (side by side, not end to end) and a perpendicular one.
    cv::Mat e = cv::Mat::zeros(60, 80, CV_8U);
    for (int k = 0; k < 3; ++k)
        for (int i = 0; i < 10; ++i) e.at<uchar>(20, 10 + 14 * k + i) = 1;
    for (int i = 0; i < 10; ++i) e.at<uchar>(26, 24 + i) = 1;
    for (int i = 0; i < 10; ++i) e.at<uchar>(35 + i, 70) = 2;
    const auto lines = chainCollinearLines(traceLines(e), 5.0, 6.0, 20.0, 3.0);
    ASSERT_EQ(lines.size(), 3u);
    EXPECT_EQ(lines[0].length(), 30);
    EXPECT_NEAR(lines[0].extent, 38.0, 1e-6);
    EXPECT_EQ(lines[1].length(), 10);
    EXPECT_EQ(lines[2].length(), 10);
    // Gaps wider than maxGap stay apart.
    EXPECT_EQ(chainCollinearLines(traceLines(e), 5.0, 3.0, 20.0, 3.0).size(), 5u);
}

TEST(Detect, SyntheticFaceRecallAndPrecision) {
    // 3 exposures x 2 noise levels; every furrow must be covered, regions must lie on furrows.
    for (const auto& c : test::scoreSyntheticFaces()) {
        const double noise = c.noise;
        const DetectionScore& s = c.score;
        const DetectResult& r = c.result;
        SCOPED_TRACE("exposure " + std::to_string(c.exposure) + " noise " + std::to_string(noise) + ": " + s.report() + " | " +
                     r.report());
        EXPECT_GE(s.recall, 0.9);
        EXPECT_GE(s.precision, 0.6);
        // Measured at noise 3, exposure 0.5 / 1 / 2: 0.842 / 0.883 / 0.961 (0.935 / 0.945 /
        // 0.973 with epsilon factor 3.0 and no fragment chaining; both were changed
        // for the face-lab recall target of issue 5).
        EXPECT_GE(s.maskPrecision, noise > 0 ? 0.8 : 0.9);
        EXPECT_TRUE(r.reason.empty());
    }
}

TEST(Detect, FeatureLinesAreRemoved) {
    test::SyntheticFaceOptions so;
    so.depthScale = 0.0;  // no furrows at all: every line comes from brows, eyes, nostrils, lips or shading
    const auto f = test::makeSyntheticFace(so);
    const DetectResult r = detectWrinkleRegions(f.image, f.landmarks);
    EXPECT_TRUE(r.regions.empty()) << r.report();
    EXPECT_EQ(cv::countNonZero(r.wrinkleMask), 0);
    std::map<std::string, int> by;
    for (const auto& l : r.removedLines) by[l.removedBy] += l.length();
    for (const char* feature : {"brows", "eyes", "mouth"}) EXPECT_GT(by[feature], 10) << feature << ": " << r.report();
    // With the feature masks switched off (zero margins, no brow depth) the same lines would survive.
    DetectOptions none;
    none.features.margin = none.features.eyeMargin = none.features.mouthMargin = 0.0;
    none.features.browDepth = 0.0;
    none.minLineLength = 8;
    EXPECT_FALSE(detectWrinkleRegions(f.image, f.landmarks, none).regions.empty());
}

TEST(ShadingEdges, ShareOfAGrooveThatTheShadingHasOrNot) {
    // One vertical groove at column 32 in the photo; the line along its trough.
    const cv::Mat img = grooveImage(32, 60.0, 150.0);
    EdgeLine line;
    for (int y = 6; y < 58; ++y) line.points.emplace_back(32, y);
    auto shading = [](double depth) {  // the same groove (or a ridge, depth < 0) in a shading image
        cv::Mat s(64, 64, CV_32F);
        for (int y = 0; y < s.rows; ++y)
            for (int x = 0; x < s.cols; ++x) s.at<float>(y, x) = float(0.6 - depth * std::exp(-0.5 * (x - 32) * (x - 32)));
        return s;
    };
    const double same = lineShadingShares(img, luminance(img), {line})[0];
    const double flat = lineShadingShares(img, shading(0.0), {line})[0];
    const double half = lineShadingShares(img, shading(0.5 * 60.0 / 150.0 * 0.6), {line})[0];
    const double ridge = lineShadingShares(img, shading(-0.1), {line})[0];
    EXPECT_NEAR(same, 1.0, 0.02);
    EXPECT_NEAR(flat, 0.0, 1e-6);
    EXPECT_GT(half, 0.25);  // a shallower trough in the shading explains part of it
    EXPECT_LT(half, 0.75);
    EXPECT_LT(ridge, -0.1);  // the opposite curvature
    // Unknown shading (0) counts for nothing; a bad size or sigma is an input error.
    EXPECT_EQ(lineShadingShares(img, cv::Mat::zeros(64, 64, CV_32F), {line})[0], 0.0);
    EXPECT_THROW(lineShadingShares(img, cv::Mat::zeros(10, 10, CV_32F), {line}), InvalidInputError);
    EXPECT_THROW(lineShadingShares(img, luminance(img), {line}, 0.0), InvalidInputError);
}

TEST(Detect, LinesThatTheFacesShadingExplainsAreRemoved) {
    const auto f = test::makeSyntheticFace();
    const DetectResult plain = detectWrinkleRegions(f.image, f.landmarks);
    ASSERT_FALSE(plain.regions.empty());
    // A flat shading explains nothing: the same lines and regions.
    DetectOptions o;
    o.shading = cv::Mat(f.image.size(), CV_32F, cv::Scalar(0.5));
    const DetectResult flat = detectWrinkleRegions(f.image, f.landmarks, o);
    EXPECT_EQ(flat.keptLines.size(), plain.keptLines.size());
    EXPECT_EQ(flat.regions.size(), plain.regions.size());
    // The photo's own luminance as the shading explains every line: all removed as "shading".
    o.shading = luminance(f.image);
    const DetectResult all = detectWrinkleRegions(f.image, f.landmarks, o);
    EXPECT_TRUE(all.regions.empty()) << all.report();
    int shading = 0;
    for (const auto& l : all.removedLines) shading += l.removedBy == "shading";
    EXPECT_EQ(size_t(shading), plain.keptLines.size()) << all.report();
    // ... except in a user box; 0 switches the test off; a shading of another size is an input error.
    o.userBoxes = {plain.regions.front().box};
    const DetectResult user = detectWrinkleRegions(f.image, f.landmarks, o);
    EXPECT_FALSE(user.keptLines.empty());
    o.userBoxes.clear();
    o.maxShadingShare = 0;
    EXPECT_EQ(detectWrinkleRegions(f.image, f.landmarks, o).keptLines.size(), plain.keptLines.size());
    o.shading = cv::Mat::zeros(10, 10, CV_32F);
    EXPECT_THROW(detectWrinkleRegions(f.image, f.landmarks, o), InvalidInputError);
}

TEST(Lines, CoherenceOfAFurrowAndOfTexture) {
    // A vertical groove runs one way: coherence near 1 along it; the same line over isotropic noise: low.
    const cv::Mat groove = luminance(grooveImage(32, 60.0, 150.0));
    cv::Mat noise(64, 64, CV_32F);
    cv::RNG rng(3);
    rng.fill(noise, cv::RNG::UNIFORM, 0.3, 0.7);
    EdgeLine line;
    for (int y = 6; y < 58; ++y) line.points.emplace_back(32, y);
    const double g = lineCoherences(groove, {line})[0], n = lineCoherences(noise, {line})[0];
    EXPECT_GT(g, 0.9);
    EXPECT_LT(n, 0.3);
    EXPECT_THROW(lineCoherences(cv::Mat(8, 8, CV_8U, cv::Scalar(1)), {line}), InvalidInputError);
    EXPECT_THROW(lineCoherences(groove, {line}, 1.0, 0.0), InvalidInputError);
    // In the detector: a bound no line reaches removes every line that is also weak (any contrast here)
    // and short of faintElongation as "incoherent"; the long ones stay.
    const auto f = test::makeSyntheticFace();
    const DetectResult plain = detectWrinkleRegions(f.image, f.landmarks);
    DetectOptions o;
    o.minLineCoherence = 1.01;
    o.incoherentContrast = 1e9;
    const DetectResult none = detectWrinkleRegions(f.image, f.landmarks, o);
    size_t round = 0;
    for (const auto& l : plain.keptLines) round += l.elongation < o.faintElongation;
    ASSERT_GT(round, 0u);
    int incoherent = 0;
    for (const auto& l : none.removedLines) incoherent += l.removedBy == "incoherent";
    EXPECT_EQ(size_t(incoherent), round);
    EXPECT_EQ(none.keptLines.size(), plain.keptLines.size() - round);
    for (const auto& l : none.keptLines) EXPECT_GE(l.elongation, o.faintElongation);
    // ... and at the default incoherentContrast, a strong line is kept whatever its coherence
    o.incoherentContrast = DetectOptions{}.incoherentContrast;
    const DetectResult weak = detectWrinkleRegions(f.image, f.landmarks, o);
    for (const auto& l : weak.removedLines) {
        if (l.removedBy == "incoherent") {
            EXPECT_LT(l.contrast, o.incoherentContrast);
        }
    }
    o.minLineCoherence = -1;
    EXPECT_THROW(detectWrinkleRegions(f.image, f.landmarks, o), InvalidInputError);
}

TEST(Detect, UserBoxesAndExcludeMask) {
    const auto f = test::makeSyntheticFace();
    DetectOptions o;
    // Exclude the forehead: no region may cover its centre any more.
    o.excludeMask = cv::Mat::zeros(f.image.size(), CV_8U);
    const cv::Point2f brow = f.landmarks.points[19];
    o.excludeMask(cv::Rect(0, 0, f.image.cols, cvRound(brow.y) - 15)).setTo(255);
    o.userBoxes = {cv::Rect(10, 400, 50, 40)};
    const DetectResult r = detectWrinkleRegions(f.image, f.landmarks, o);
    int user = 0;
    for (const auto& g : r.regions) {
        if (g.source == "user") {
            ++user;
            EXPECT_EQ(g.box, cv::Rect(10, 400, 50, 40));
        } else {
            EXPECT_GT(g.box.y + g.box.height, cvRound(brow.y) - 15 - r.regionMarginUsed - 1) << g.box;
        }
    }
    EXPECT_EQ(user, 1);
    EXPECT_EQ(cv::countNonZero(r.wrinkleMask(cv::Rect(0, 0, f.image.cols, cvRound(brow.y) - 15 - o.neighbourhood - 1))), 0);
    // Regions JSON round trip: a regions file can be fed back as user boxes.
    const auto dir = test::tempDir("detect_json");
    writeRegionsJson((dir / "regions.json").string(), r);
    const auto boxes = readUserBoxes((dir / "regions.json").string());
    ASSERT_EQ(boxes.size(), r.regions.size());
    for (size_t i = 0; i < boxes.size(); ++i) EXPECT_EQ(boxes[i], r.regions[i].box);
    EXPECT_EQ(parseBox("1,2,3,4"), cv::Rect(1, 2, 3, 4));
    EXPECT_THROW(parseBox("1,2,3"), InvalidInputError);
    EXPECT_THROW(parseBox("1,2,0,4"), InvalidInputError);
    // Wrong exclude mask size is an input error.
    o.excludeMask = cv::Mat::zeros(10, 10, CV_8U);
    EXPECT_THROW(detectWrinkleRegions(f.image, f.landmarks, o), InvalidInputError);
    std::filesystem::remove_all(dir);
}

TEST(Detect, BadInputsGiveClearOutcomes) {
    const FaceLandmarks lm = test::templateLandmarks({170, 110}, 300);
    // All one colour: no edge points, empty list with a reason.
    const cv::Mat flat(480, 640, CV_8UC3, cv::Scalar(120, 130, 140));
    DetectResult r = detectWrinkleRegions(flat, lm);
    EXPECT_TRUE(r.regions.empty());
    EXPECT_NE(r.reason.find("no edge points"), std::string::npos) << r.reason;
    // 1x1 image.
    r = detectWrinkleRegions(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(7)), FaceLandmarks{});
    EXPECT_TRUE(r.regions.empty());
    EXPECT_NE(r.reason.find("too small"), std::string::npos) << r.reason;
    // No face: empty list with the landmark source's reason.
    FaceLandmarks none;
    none.reason = "no face found by dlib's HOG detector";
    r = detectWrinkleRegions(test::makeSyntheticFace().image, none);
    EXPECT_TRUE(r.regions.empty());
    EXPECT_NE(r.reason.find("no face"), std::string::npos) << r.reason;
    // 16-bit and 4-channel images work directly and through the PNG reader.
    const auto f = test::makeSyntheticFace();
    cv::Mat img16, img4;
    f.image.convertTo(img16, CV_16UC3, 257.0);
    cv::cvtColor(f.image, img4, cv::COLOR_BGR2BGRA);
    const size_t n8 = detectWrinkleRegions(f.image, f.landmarks).regions.size();
    EXPECT_EQ(detectWrinkleRegions(img16, f.landmarks).regions.size(), n8);
    EXPECT_EQ(detectWrinkleRegions(img4, f.landmarks).regions.size(), n8);
    const auto dir = test::tempDir("detect_png");
    ASSERT_TRUE(cv::imwrite((dir / "a16.png").string(), img16));
    ASSERT_TRUE(cv::imwrite((dir / "a4.png").string(), img4));
    EXPECT_EQ(detectWrinkleRegions(readColorImage((dir / "a16.png").string()), f.landmarks).regions.size(), n8);
    EXPECT_EQ(detectWrinkleRegions(readColorImage((dir / "a4.png").string()), f.landmarks).regions.size(), n8);
    std::filesystem::remove_all(dir);
    // Unsupported pixel types, empty images and bad options are input errors.
    EXPECT_THROW(detectWrinkleRegions(cv::Mat(), lm), InvalidInputError);
    EXPECT_THROW(detectWrinkleRegions(cv::Mat(20, 20, CV_64FC1, cv::Scalar(0)), lm), InvalidInputError);
    EXPECT_THROW(detectWrinkleRegions(cv::Mat(20, 20, CV_8UC2, cv::Scalar(0)), lm), InvalidInputError);
    DetectOptions bad;
    bad.neighbourhood = -1;
    EXPECT_THROW(detectWrinkleRegions(flat, lm, bad), InvalidInputError);
    // The overlay draws every case without throwing.
    EXPECT_EQ(drawDetectOverlay(flat, detectWrinkleRegions(flat, lm)).type(), CV_8UC3);
    EXPECT_EQ(drawDetectOverlay(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(1)),
                                detectWrinkleRegions(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(1)), none)).size(), cv::Size(1, 1));
}

TEST(DetectFaceLab, RendersWithKnownWrinkles) {
    // A reduced set of the benchmark's cases (tests/bench/detect_bench.cpp runs 24):
    // four identities, four expressions, three lights, all three exposures, three noise levels.
    double recall = 0, precision = 0, mask = 0;
    const std::vector<int> cases{0, 4, 9, 16};
    for (int i : cases) {
        const test::FaceLabCase c = test::makeFaceLabCase(i);
        ASSERT_TRUE(c.landmarks.found()) << c.name << ": " << c.landmarks.reason;
        ASSERT_GE(c.truth.size(), 10u) << c.name;
        DetectOptions o;
        o.excludeMask = c.outsideMesh;
        const DetectResult r = detectWrinkleRegions(c.image, c.landmarks, o);
        const DetectionScore sr = scoreDetection(r, c.truth, c.truthMask);
        const DetectionScore sp = scoreDetection(r, test::allWrinkles(c), c.truthMask);
        SCOPED_TRACE(c.name + ": " + sr.report() + " | " + sp.report() + " | " + r.report());
        EXPECT_GE(sr.recall, 0.7);
        EXPECT_GE(sp.maskPrecision, 0.85);
        // Feature lines (lips, eyelids, nostrils, brows) are removed: lines were seen on the
        // mouth, and no kept pixel lies on a feature mask.
        int mouth = 0;
        for (const auto& l : r.removedLines) mouth += l.removedBy == "mouth" ? 1 : 0;
        EXPECT_GT(mouth, 0);
        for (const auto& l : r.keptLines)
            for (const auto& p : l.points) ASSERT_EQ(r.features.labels.at<uchar>(p), 0) << p;
        recall += sr.recall;
        precision += sp.precision;
        mask += sp.maskPrecision;
    }
    // Measured: mean recall 0.872, precision 0.886, mask precision 0.959.
    EXPECT_GE(recall / cases.size(), 0.85);
    EXPECT_GE(precision / cases.size(), 0.8);
    EXPECT_GE(mask / cases.size(), 0.9);
}

TEST(DetectFaceLab, WrinkleFreeRenderHasLittleRegionArea) {
    test::FaceLabCaseOptions co;
    co.wrinkles = false;
    const test::FaceLabCase c = test::makeFaceLabCase(4, co);
    DetectOptions o;
    o.excludeMask = c.outsideMesh;
    const DetectResult r = detectWrinkleRegions(c.image, c.landmarks, o);
    long long area = 0;
    for (const auto& g : r.regions) area += g.box.area();
    const double faceArea = cv::countNonZero(r.features.face);
    EXPECT_LT(area, 0.03 * faceArea) << r.report();
}

TEST(Landmarks, MeshProjectionAndJson) {
    Eigen::MatrixX3d V(68, 3);
    std::vector<int> idx;
    for (int i = 0; i < 68; ++i) {
        V.row(i) << 0.01 * (i % 10), 0.01 * (i / 10), 1.0;
        idx.push_back(i);
    }
    Camera cam;  // identity pose, Kinect intrinsics
    const FaceLandmarks lm = projectMeshLandmarks(V, idx, cam);
    ASSERT_TRUE(lm.found());
    EXPECT_NEAR(lm.points[13].x, 525.0 * 0.03 + 319.5, 1e-3);
    EXPECT_NEAR(lm.points[13].y, 525.0 * 0.01 + 239.5, 1e-3);
    EXPECT_EQ(lm.source, "mesh");
    // Behind the camera: not found, with a reason.
    Eigen::MatrixX3d W = V;
    W(5, 2) = -1.0;
    const FaceLandmarks behind = projectMeshLandmarks(W, idx, cam);
    EXPECT_FALSE(behind.found());
    EXPECT_NE(behind.reason.find("behind"), std::string::npos);
    EXPECT_THROW(projectMeshLandmarks(V, std::vector<int>(67, 0), cam), InvalidInputError);
    EXPECT_THROW(projectMeshLandmarks(V, std::vector<int>(68, 99), cam), InvalidInputError);
    // JSON round trip.
    const FaceLandmarks back = landmarksFromJson(toJson(lm));
    ASSERT_TRUE(back.found());
    for (int i = 0; i < 68; ++i) EXPECT_NEAR(cv::norm(back.points[i] - lm.points[i]), 0.0, 1e-3);
    EXPECT_THROW(landmarksFromJson(nlohmann::json::array()), InvalidInputError);
    // the mirror spread travels with the points when set, and a bad one is refused
    EXPECT_TRUE(back.mirrorSpread.empty());
    EXPECT_FALSE(toJson(lm).contains("mirror_spread"));
    FaceLandmarks spread = lm;
    for (int i = 0; i < 68; ++i) spread.mirrorSpread.push_back(0.25f * float(i));
    const FaceLandmarks backSpread = landmarksFromJson(toJson(spread));
    ASSERT_EQ(backSpread.mirrorSpread.size(), 68u);
    for (int i = 0; i < 68; ++i) EXPECT_FLOAT_EQ(backSpread.mirrorSpread[size_t(i)], 0.25f * float(i));
    nlohmann::json bad = toJson(spread);
    bad["mirror_spread"][3] = -1.0;
    EXPECT_THROW(landmarksFromJson(bad), InvalidInputError);
    bad["mirror_spread"] = nlohmann::json::array({1.0, 2.0});
    EXPECT_THROW(landmarksFromJson(bad), InvalidInputError);
}

TEST(Landmarks, DlibMissingModelIsAnIoError) {
#if WRINKLE_HAVE_DLIB
    DlibLandmarkOptions o;
    o.modelPath = "/nonexistent/shape_predictor_68_face_landmarks.dat";
    try {
        DlibLandmarkDetector d(o);
        FAIL() << "expected IoError";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/"), std::string::npos);
    }
#else
    EXPECT_THROW(DlibLandmarkDetector{}, Error);
#endif
}

TEST(Landmarks, MirrorCorrespondenceIsAnInvolutionThatFollowsTheFace) {
    for (int i = 0; i < kNumFaceLandmarks; ++i) {
        EXPECT_EQ(mirroredLandmark(mirroredLandmark(i)), i) << i;
        // a left-right pair stays in its group (jaw, brows, nose, eyes, outer and inner lips)
        const int groups[] = {0, 17, 27, 36, 48, 60, 68};
        for (int g = 0; g < 6; ++g)
            if (i >= groups[g] && i < groups[g + 1]) {
                EXPECT_TRUE(mirroredLandmark(i) >= groups[g] && mirroredLandmark(i) < groups[g + 1]) << i;
            }
    }
    for (int i : {8, 27, 28, 29, 30, 33, 51, 57, 62, 66}) EXPECT_EQ(mirroredLandmark(i), i);
    EXPECT_EQ(mirroredLandmark(36), 45);
    EXPECT_EQ(mirroredLandmark(48), 54);
    EXPECT_THROW(mirroredLandmark(68), InvalidInputError);
    EXPECT_THROW(mirroredLandmark(-1), InvalidInputError);
    // on the ICT face (near mirror-symmetric about x = 0), landmark i's vertex mirrors onto landmark m(i)'s
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    const Eigen::MatrixX3d& V = model.rig.neutral.vertices;
    std::vector<cv::Point2f> front;  // the face seen from the front: x right, y down (pixels = mm, centred at 100)
    for (int i = 0; i < kNumFaceLandmarks; ++i) {
        const Eigen::RowVector3d a = V.row(model.rig.landmarkVertices[size_t(i)]),
                                 b = V.row(model.rig.landmarkVertices[size_t(mirroredLandmark(i))]);
        EXPECT_LT(mm * (a - Eigen::RowVector3d(-b.x(), b.y(), b.z())).norm(), 3.0) << i;
        front.emplace_back(float(100.0 + mm * a.x()), float(100.0 - mm * a.y()));
    }
    // the front view in a 201 px wide image (x = 100 on the midline): mirroring maps it onto itself,
    // and mirroring twice gives any points back exactly
    const std::vector<cv::Point2f> m = mirrorLandmarks(front, 201);
    for (int i = 0; i < kNumFaceLandmarks; ++i) EXPECT_LT(cv::norm(m[size_t(i)] - front[size_t(i)]), 3.0) << i;
    std::vector<cv::Point2f> any;
    for (int i = 0; i < kNumFaceLandmarks; ++i) any.emplace_back(float(3 * i), float(i * i % 50));
    const std::vector<cv::Point2f> twice = mirrorLandmarks(mirrorLandmarks(any, 640), 640);
    for (int i = 0; i < kNumFaceLandmarks; ++i) EXPECT_EQ(twice[size_t(i)], any[size_t(i)]);
    EXPECT_EQ(mirrorLandmarks(any, 640)[45], cv::Point2f(639.0f - any[36].x, any[36].y));
    EXPECT_THROW(mirrorLandmarks(std::vector<cv::Point2f>(10), 640), InvalidInputError);
}

#if WRINKLE_HAVE_DLIB
class DlibDetect : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        if (std::filesystem::is_regular_file(defaultLandmarkModelPath())) detector = new DlibLandmarkDetector();
    }
    static void TearDownTestSuite() {
        delete detector;
        detector = nullptr;
    }
    static DlibLandmarkDetector* detector;
};
DlibLandmarkDetector* DlibDetect::detector = nullptr;

TEST_F(DlibDetect, NoFaceInFlatOrTinyImages) {
    if (!detector) GTEST_SKIP() << "dlib model not installed: " << defaultLandmarkModelPath();
    for (const cv::Mat& img : {cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(128)), cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(0))}) {
        const FaceLandmarks lm = detector->detect(img);
        EXPECT_FALSE(lm.found());
        EXPECT_NE(lm.reason.find("no face"), std::string::npos) << lm.reason;
        const DetectResult r = detectWrinkleRegions(img, lm);
        EXPECT_TRUE(r.regions.empty());
        EXPECT_FALSE(r.reason.empty());
    }
}

TEST_F(DlibDetect, MirrorAveragedLandmarksAreMirrorEquivariant) {
    // with mirrorAverage the points of a face and those of its mirror image (in the mirrored box)
    // are each other's mirror (the same two predictor runs, averaged), and lie near the plain points
    if (!std::filesystem::is_regular_file(defaultLandmarkModelPath())) GTEST_SKIP() << "dlib model not installed";
    const FaceModel model = loadDefaultFaceModel();
    CaptureOptions co;
    co.depthNoise = co.rgbNoise = false;
    const CaptureFrame fr = renderCapture(model.rig, Eigen::VectorXd::Zero(model.rig.numShapes()),
                                          frontalHeadPose(model.rig, 0.5, 15.0), co, 1);
    const FaceLandmarks plain = detector->detect(fr.rgb);
    ASSERT_TRUE(plain.found()) << plain.report();
    DlibLandmarkOptions o;
    o.mirrorAverage = true;
    DlibLandmarkDetector tta(o);
    const cv::Rect2f box(std::round(plain.faceBox.x), std::round(plain.faceBox.y), std::round(plain.faceBox.width),
                         std::round(plain.faceBox.height));
    const FaceLandmarks a = tta.detectInBox(fr.rgb, box);
    cv::Mat flipped;
    cv::flip(fr.rgb, flipped, 1);
    const FaceLandmarks b =
        tta.detectInBox(flipped, cv::Rect2f(float(fr.rgb.cols) - box.x - box.width, box.y, box.width, box.height));
    ASSERT_TRUE(a.found() && b.found());
    const std::vector<cv::Point2f> back = mirrorLandmarks(b.points, fr.rgb.cols);
    // the direct-vs-mirrored spread: 68 distances >= 0, the same landmark's in the mirror image,
    // not all 0 (the predictor is not mirror-symmetric), none without mirrorAverage
    EXPECT_TRUE(plain.mirrorSpread.empty());
    ASSERT_EQ(a.mirrorSpread.size(), 68u);
    ASSERT_EQ(b.mirrorSpread.size(), 68u);
    double maxSpread = 0;
    for (int i = 0; i < kNumFaceLandmarks; ++i) {
        EXPECT_GE(a.mirrorSpread[size_t(i)], 0.0f) << i;
        EXPECT_NEAR(a.mirrorSpread[size_t(i)], b.mirrorSpread[size_t(mirroredLandmark(i))], 1e-3) << i;
        maxSpread = std::max(maxSpread, double(a.mirrorSpread[size_t(i)]));
    }
    // the mean lies halfway between the two runs: the direct run is spread / 2 from it
    const FaceLandmarks direct = detector->detectInBox(fr.rgb, box);
    ASSERT_TRUE(direct.found());
    for (int i = 0; i < kNumFaceLandmarks; ++i)
        EXPECT_NEAR(cv::norm(direct.points[size_t(i)] - a.points[size_t(i)]), 0.5 * a.mirrorSpread[size_t(i)], 1e-3) << i;
    EXPECT_GT(maxSpread, 0.0);
    EXPECT_LT(maxSpread, 0.2 * plain.faceWidth());
    double moved = 0;
    for (int i = 0; i < kNumFaceLandmarks; ++i) {
        EXPECT_LT(cv::norm(back[size_t(i)] - a.points[size_t(i)]), 1e-3) << i;
        moved = std::max(moved, cv::norm(a.points[size_t(i)] - plain.points[size_t(i)]));
    }
    EXPECT_GT(moved, 0.0);                      // the mirrored run counts
    EXPECT_LT(moved, 0.1 * plain.faceWidth());  // and agrees with the plain one
    // box jitter: more runs averaged, still near the plain points
    o.mirrorAverage = false;
    o.boxJitter = 4;
    DlibLandmarkDetector jitter(o);
    const FaceLandmarks j = jitter.detectInBox(fr.rgb, box);
    ASSERT_TRUE(j.found());
    for (int i = 0; i < kNumFaceLandmarks; ++i)
        EXPECT_LT(cv::norm(j.points[size_t(i)] - plain.points[size_t(i)]), 0.1 * plain.faceWidth()) << i;
}

TEST_F(DlibDetect, BidenPhotoForeheadRegions) {
    WRINKLE_REQUIRE_DATA("photos");
    if (!detector) GTEST_SKIP() << "dlib model not installed: " << defaultLandmarkModelPath();
    const cv::Mat img = readColorImage(data + "/photos/biden.jpg");
    const FaceLandmarks lm = detector->detect(img);
    ASSERT_TRUE(lm.found()) << lm.report();
    EXPECT_EQ(lm.points.size(), 68u);
    // Sanity of the landmarks: eyes above the mouth, brows above the eyes, face inside the image.
    EXPECT_LT(lm.points[19].y, lm.points[37].y);
    EXPECT_LT(lm.points[37].y, lm.points[51].y);
    EXPECT_GT(lm.faceWidth(), 200.0);
    const DetectResult r = detectWrinkleRegions(img, lm);
    float browTop = 1e9f;
    for (int i = 17; i <= 26; ++i) browTop = std::min(browTop, lm.points[i].y);
    int forehead = 0;
    for (const auto& g : r.regions)
        if (g.source == "auto" && g.box.y + g.box.height < browTop && g.box.x > lm.points[0].x && g.box.x + g.box.width < lm.points[16].x)
            ++forehead;
    EXPECT_GE(forehead, 1) << r.report();
    const auto dir = test::tempDir("detect_biden");
    writeImage((dir / "overlay.png").string(), drawDetectOverlay(img, r));
    EXPECT_TRUE(std::filesystem::file_size(dir / "overlay.png") > 1000);
    std::filesystem::remove_all(dir);
}
#endif
