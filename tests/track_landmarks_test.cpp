// Tracker with 2D landmarks (paper 4.1: "features could be 3D sample points or 2D
// sparse features detected from RGB images"): shapes whose motion is mostly
// tangential to the skin are nearly invisible to point-to-plane depth terms, and
// the landmark term must recover them. Landmarks are the true projections of the
// rig's 68 landmark vertices plus 1 px Gaussian noise (a good detector).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "test_support.hpp"
#include "track_sequence.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/track/rgb_landmarks.hpp"
#include "wrinkle/track/tracker.hpp"

using namespace wrinkle;

namespace {

Rig smallFace() {
    FaceLabOptions o;
    o.columns = 81;
    o.rows = 67;
    return builtinFace(o);
}

struct Score {
    test::TrackScore all;
    double activeMae = 0;  // mean |error| of the moving shapes only
};

Score track(const Rig& rig, const test::PerformanceOptions& po, const TrackerOptions& to, const char* label) {
    test::Performance perf(rig, po);
    Tracker tracker(rig, to);
    Score s;
    int count = 0;
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult r = tracker.track(perf.frame(i));
        s.all.add(perf, i, r, i >= 5);  // the first frames fill the depth smoothing window
        if (i < 5) continue;
        for (int a : perf.activeShapes()) s.activeMae += std::abs(r.weights[a] - perf.weights(i)[a]), ++count;
    }
    s.all.finish();
    s.activeMae /= std::max(1, count);
    std::printf("%-18s weight MAE %.4f (moving shapes %.4f), vertex %.3f mm, pose %.3f mm / %.3f deg, flagged %d\n", label,
                s.all.weightMae, s.activeMae, s.all.vertexMm, s.all.translationMm, s.all.rotationDeg, s.all.flagged);
    return s;
}

}  // namespace

TEST(TrackerLandmarks, LandmarksRecoverShapesThatDepthBarelySees) {
    const Rig rig = smallFace();
    // smile and grin are 0.91 collinear in depth (grin's extra is lip parting, along
    // the surface); mouthLeft moves the lips sideways (0.39 mm rms normal motion per
    // unit); eyeBlinkLeft moves the lid 4 mm down, 0.11 mm rms along the normals.
    // Measured: moving-shape weight error 0.209 -> 0.096, all shapes 0.045 -> 0.024,
    // vertex 0.54 -> 0.34 mm, rotation 0.33 -> 0.20 deg.
    test::PerformanceOptions po;
    po.frames = 60;
    po.fastTurnDeg = 0;
    po.shapes = {rig.find("grin"), rig.find("mouthLeft"), rig.find("eyeBlinkLeft")};
    po.landmarkNoisePx = 1.0;
    TrackerOptions depthOnly;
    TrackerOptions withLandmarks;
    withLandmarks.landmarkWeight = 0.1;
    const auto d = track(rig, po, depthOnly, "depth only:");
    const auto l = track(rig, po, withLandmarks, "depth + landmarks:");
    EXPECT_EQ(d.all.flagged, 0);
    EXPECT_EQ(l.all.flagged, 0);
    EXPECT_LT(l.activeMae, 0.7 * d.activeMae);
    EXPECT_LT(l.all.weightMae, 0.7 * d.all.weightMae);
    EXPECT_LT(l.all.weightMae, 0.04);
    EXPECT_LT(l.all.vertexMm, 0.8 * d.all.vertexMm);
    EXPECT_LT(l.all.rotationDeg, 0.85 * d.all.rotationDeg);
    // Frames without landmarks (a detector miss) or with a wrong count fall back to depth.
    test::PerformanceOptions none = po;
    none.landmarkNoisePx = -1;
    const auto n = track(rig, none, withLandmarks, "weight, no marks:");
    EXPECT_NEAR(n.all.weightMae, d.all.weightMae, 1e-12);
}

namespace {

// A "detector" that finds the one bright square in its image and reports 68 points
// around it (a grid from the square's top-left, 8 px apart), so the landmarker's crop offsets show.
class SquareDetector : public LandmarkDetector {
public:
    int calls = 0;
    cv::Size lastSize;
    FaceLandmarks detect(const cv::Mat& image) override {
        ++calls;
        lastSize = image.size();
        FaceLandmarks f;
        cv::Mat grey;
        cv::extractChannel(image, grey, 0);
        cv::Point at;
        double mx = 0;
        cv::minMaxLoc(grey, nullptr, &mx, nullptr, &at);
        if (mx < 128) {
            f.reason = "no face found";
            return f;
        }
        for (int i = 0; i < kNumFaceLandmarks; ++i) f.points.emplace_back(at.x + 8 * (i % 10), at.y + 8 * (i / 10));
        return f;
    }
};

Frame squareFrame(int x, int y) {
    Frame f;
    f.intrinsics = Intrinsics::kinect();
    f.depth = cv::Mat(480, 640, CV_32F, cv::Scalar(0.7f));
    f.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
    cv::rectangle(f.rgb, cv::Rect(x, y, 20, 20), cv::Scalar(255, 255, 255), cv::FILLED);
    return f;
}

}  // namespace

TEST(TrackerLandmarks, RgbLandmarkerTracksTheFaceBoxInFullImageCoordinates) {
    auto det = std::make_unique<SquareDetector>();
    SquareDetector* d = det.get();
    RgbLandmarker lm(std::move(det));
    Frame f = squareFrame(300, 200);
    ASSERT_TRUE(lm.annotate(f));
    EXPECT_EQ(d->lastSize, cv::Size(640, 480));  // first frame: whole image
    ASSERT_EQ(f.landmarks.size(), 68u);
    EXPECT_FALSE(f.landmarks[5].allFinite());  // jaw contour left out
    EXPECT_NEAR(f.landmarks[20].x(), 300.0, 1e-9);
    EXPECT_NEAR(f.landmarks[20].y(), 216.0, 1e-9);
    // Next frame: the square moved a little; the detector sees only a crop around the
    // last box, and the points come back in full-image pixels.
    Frame g = squareFrame(304, 203);
    ASSERT_TRUE(lm.annotate(g));
    EXPECT_LT(d->lastSize.width, 640);
    EXPECT_NEAR(g.landmarks[20].x(), 304.0, 1e-9);
    EXPECT_NEAR(g.landmarks[67].x(), 304.0 + 56, 1e-9);
    EXPECT_NEAR(g.landmarks[67].y(), 203.0 + 48, 1e-9);
    // The face jumped out of the crop: a full-image search finds it again.
    Frame h = squareFrame(50, 400);
    ASSERT_TRUE(lm.annotate(h));
    EXPECT_NEAR(h.landmarks[30].x(), 50.0, 1e-9);
    EXPECT_EQ(lm.stats().fullSearches, 2);
    // No colour image: false with a reason, no landmarks.
    Frame n = squareFrame(50, 400);
    n.rgb.release();
    EXPECT_FALSE(lm.annotate(n));
    EXPECT_TRUE(n.landmarks.empty());
    EXPECT_EQ(lm.lastReason(), "no rgb image");
    EXPECT_EQ(lm.stats().noRgb, 1);
    EXPECT_THROW(RgbLandmarker(nullptr), InvalidInputError);
}

namespace {

// SquareDetector with a face box (the square grown by 10 px, like a detector's own box
// convention) and a box-only mode that looks for the square inside the box alone.
class BoxSquareDetector : public SquareDetector {
public:
    int boxCalls = 0;
    cv::Rect2f lastBox;
    FaceLandmarks detect(const cv::Mat& image) override {
        FaceLandmarks f = SquareDetector::detect(image);
        if (f.found()) f.faceBox = cv::Rect2f(f.points[0].x - 10, f.points[0].y - 10, 92, 76);
        return f;
    }
    FaceLandmarks detectInBox(const cv::Mat& image, const cv::Rect2f& box) override {
        ++boxCalls;
        lastBox = box;
        const cv::Rect r = cv::Rect(box) & cv::Rect(0, 0, image.cols, image.rows);
        FaceLandmarks f = SquareDetector::detect(image(r));
        for (auto& p : f.points) p += cv::Point2f(static_cast<float>(r.x), static_cast<float>(r.y));
        f.faceBox = box;
        return f;
    }
};

}  // namespace

TEST(TrackerLandmarks, RgbLandmarkerRunsOnlyTheShapeStepOnATrackedBox) {
    auto det = std::make_unique<BoxSquareDetector>();
    BoxSquareDetector* d = det.get();
    RgbLandmarker lm(std::move(det));
    Frame f = squareFrame(300, 200);
    ASSERT_TRUE(lm.annotate(f));  // first frame: a face search
    EXPECT_EQ(d->boxCalls, 0);
    // Next frames: the box comes from the last landmarks in the searched box's relation to
    // them (10 px above and left of the first point), and no search runs.
    Frame g = squareFrame(304, 203);
    ASSERT_TRUE(lm.annotate(g));
    EXPECT_EQ(d->boxCalls, 1);
    EXPECT_EQ(d->calls, 2);  // the box step's own inner call
    EXPECT_NEAR(d->lastBox.x, 290.0, 1e-3);
    EXPECT_NEAR(d->lastBox.y, 190.0, 1e-3);
    EXPECT_NEAR(d->lastBox.width, 92.0, 1e-3);
    EXPECT_NEAR(g.landmarks[20].x(), 304.0, 1e-9);
    EXPECT_NEAR(g.landmarks[20].y(), 219.0, 1e-9);
    EXPECT_EQ(lm.stats().tracked, 1);
    // The face left the box: lost, then the crop and full-image searches find it.
    Frame h = squareFrame(50, 400);
    ASSERT_TRUE(lm.annotate(h));
    EXPECT_NEAR(h.landmarks[30].x(), 50.0, 1e-9);
    EXPECT_EQ(lm.stats().lost, 1);
    EXPECT_EQ(lm.stats().fullSearches, 2);
    // trackBox off: the face search on every frame, never the box step.
    RgbLandmarkOptions o;
    o.trackBox = false;
    auto det2 = std::make_unique<BoxSquareDetector>();
    BoxSquareDetector* d2 = det2.get();
    RgbLandmarker search(std::move(det2), o);
    Frame a = squareFrame(300, 200), b = squareFrame(304, 203);
    ASSERT_TRUE(search.annotate(a));
    ASSERT_TRUE(search.annotate(b));
    EXPECT_EQ(d2->boxCalls, 0);
    EXPECT_NEAR(b.landmarks[20].x(), 304.0, 1e-9);
}

// shapeEvery 2: on a tracked box the shape step runs every other frame; the frames between get no
// landmarks (a reason, no detector call) and the next step starts from the last box.
TEST(TrackerLandmarks, RgbLandmarkerRunsTheShapeStepOnEveryNthFrame) {
    RgbLandmarkOptions o;
    o.shapeEvery = 2;
    o.redetectEvery = 0;
    auto det = std::make_unique<BoxSquareDetector>();
    BoxSquareDetector* d = det.get();
    RgbLandmarker lm(std::move(det), o);
    Frame f0 = squareFrame(300, 200);
    ASSERT_TRUE(lm.annotate(f0));  // the first frame: a face search
    int found = 1;
    for (int i = 1; i <= 6; ++i) {
        Frame f = squareFrame(300 + i, 200);
        const int before = d->calls;
        const bool got = lm.annotate(f);
        if (i % 2 == 1) {
            EXPECT_FALSE(got) << i;
            EXPECT_TRUE(f.landmarks.empty());
            EXPECT_EQ(d->calls, before) << "no detector call between shape steps";
            EXPECT_NE(lm.lastReason().find("every 2"), std::string::npos) << lm.lastReason();
        } else {
            ASSERT_TRUE(got) << i << ": " << lm.lastReason();
            EXPECT_NEAR(f.landmarks[20].x(), 300.0 + i, 1e-9);
            ++found;
        }
    }
    EXPECT_EQ(lm.stats().found, found);
    EXPECT_EQ(lm.stats().skipped, 3);
    EXPECT_EQ(lm.stats().tracked, 3);
    EXPECT_EQ(lm.stats().fullSearches, 1);
    EXPECT_NE(lm.stats().report().find("3 between shape steps"), std::string::npos) << lm.stats().report();
}

namespace {

// BoxSquareDetector that records its region searches (LandmarkDetector::detectInRegion: the
// default, detect() on the crop, after the call is noted).
class RegionSquareDetector : public BoxSquareDetector {
public:
    int regionCalls = 0;
    cv::Rect lastRegion;
    double lastScale = 0;
    FaceLandmarks detectInRegion(const cv::Mat& image, const cv::Rect& region, double scale) override {
        ++regionCalls;
        lastRegion = region;
        lastScale = scale;
        return LandmarkDetector::detectInRegion(image, region, scale);
    }
};

}  // namespace

TEST(TrackerLandmarks, RgbLandmarkerRedetectsNearTheLastFaceAtAReducedScale) {
    auto det = std::make_unique<RegionSquareDetector>();
    RegionSquareDetector* d = det.get();
    RgbLandmarkOptions o;
    o.redetectEvery = 4;
    o.searchFacePx = 36;  // the landmarks' box is 72 px wide: the search runs at half size
    RgbLandmarker lm(std::move(det), o);
    for (int i = 0; i < 4; ++i) {
        Frame f = squareFrame(300 + i, 200);
        ASSERT_TRUE(lm.annotate(f)) << i;
        EXPECT_NEAR(f.landmarks[20].x(), 300.0 + i, 1e-9);
    }
    // Frame 1: the whole image; 2-3: the tracked box; 4: the periodic search, near the last
    // face only (its landmarks' box, 72 x 48 px at (302, 200), grown by 15 % per side).
    EXPECT_EQ(lm.stats().fullSearches, 1);
    EXPECT_EQ(lm.stats().tracked, 2);
    EXPECT_EQ(d->regionCalls, 1);
    EXPECT_EQ(lm.stats().boxSearches, 1);
    EXPECT_NEAR(d->lastScale, 0.5, 1e-12);
    EXPECT_NEAR(d->lastRegion.x, 302 - 0.15 * 72, 1.0);
    EXPECT_NEAR(d->lastRegion.y, 200 - 0.15 * 48, 1.0);
    EXPECT_NEAR(d->lastRegion.width, 1.3 * 72, 1.5);
    EXPECT_NEAR(d->lastRegion.height, 1.3 * 48, 1.5);
    // The default region search returns full-image pixels (the crop's offset added back).
    EXPECT_LT(d->lastSize.width, 200);
    // A large face is never searched for above full size.
    RgbLandmarkOptions big = o;
    big.searchFacePx = 500;
    auto det2 = std::make_unique<RegionSquareDetector>();
    RegionSquareDetector* d2 = det2.get();
    RgbLandmarker lm2(std::move(det2), big);
    for (int i = 0; i < 4; ++i) {
        Frame f = squareFrame(300, 200);
        ASSERT_TRUE(lm2.annotate(f));
    }
    EXPECT_EQ(d2->lastScale, 1.0);
}

TEST(TrackerLandmarks, RgbLandmarkerWaitsBeforeSearchingAgainWhenThereIsNoFace) {
    auto det = std::make_unique<SquareDetector>();
    SquareDetector* d = det.get();
    RgbLandmarkOptions o;
    o.searchRetryFrames = 5;
    RgbLandmarker lm(std::move(det), o);
    Frame empty = squareFrame(0, 0);
    empty.rgb.setTo(cv::Scalar(0, 0, 0));
    for (int i = 0; i < 6; ++i) {
        Frame f = empty;
        EXPECT_FALSE(lm.annotate(f));
        EXPECT_TRUE(f.landmarks.empty());
        if (i == 1) {
            EXPECT_NE(lm.lastReason().find("the next one in 4 frames"), std::string::npos) << lm.lastReason();
        }
    }
    EXPECT_EQ(d->calls, 2);  // frames 1 and 6
    EXPECT_EQ(lm.stats().fullSearches, 2);
    EXPECT_EQ(lm.stats().waited, 4);
    EXPECT_NE(lm.stats().report().find("4 waiting for the next search"), std::string::npos) << lm.stats().report();
    // A face appears while waiting: found at the next due search (4 frames later), then on every frame.
    for (int i = 0; i < 4; ++i) {
        Frame f = squareFrame(300, 200);
        EXPECT_FALSE(lm.annotate(f));
    }
    EXPECT_EQ(lm.stats().found, 0);
    for (int i = 0; i < 3; ++i) {
        Frame f = squareFrame(300, 200);
        EXPECT_TRUE(lm.annotate(f)) << i;
    }
    EXPECT_EQ(lm.stats().found, 3);
    // searchRetryFrames 0: every frame searches.
    o.searchRetryFrames = 0;
    auto det2 = std::make_unique<SquareDetector>();
    SquareDetector* d2 = det2.get();
    RgbLandmarker every(std::move(det2), o);
    for (int i = 0; i < 3; ++i) {
        Frame g = empty;
        every.annotate(g);
    }
    EXPECT_EQ(d2->calls, 3);
}

TEST(TrackerLandmarks, DetectorOffsetIsLearnedOnline) {
    // A detector whose eye and brow points sit 4 px above the rig's landmark vertices
    // (dlib on ICT renders: 3.6 px): raw, the landmark term pulls the lid and brow
    // shapes; with the running per-landmark offset (landmarkBiasFrames) it does not.
    const Rig rig = smallFace();
    test::PerformanceOptions po;
    po.frames = 60;
    po.fastTurnDeg = 0;
    po.shapes = {rig.find("grin"), rig.find("eyeBlinkLeft"), rig.find("browRaiser")};
    po.landmarkNoisePx = 1.0;
    auto run = [&](int biasFrames) {
        test::Performance perf(rig, po);
        TrackerOptions to;
        to.landmarkWeight = 0.1;
        to.landmarkBiasFrames = biasFrames;
        Tracker tracker(rig, to);
        test::TrackScore s;
        for (int i = 0; i < perf.size(); ++i) {
            Frame f = perf.frame(i);
            for (int l = 17; l < 48 && l < static_cast<int>(f.landmarks.size()); ++l) f.landmarks[l].y() -= 4.0;
            s.add(perf, i, tracker.track(f), i >= 20);
        }
        s.finish();
        return s;
    };
    const auto raw = run(0), learned = run(30);
    std::printf("offset landmarks: raw weight MAE %.4f, vertex %.3f mm; learned offset %.4f, %.3f mm\n", raw.weightMae,
                raw.vertexMm, learned.weightMae, learned.vertexMm);
    EXPECT_LT(learned.weightMae, 0.8 * raw.weightMae);
    EXPECT_LT(learned.vertexMm, raw.vertexMm);
}

#if WRINKLE_HAVE_DLIB
// The dlib tests below share one start: the Biden portrait and its full detection with the
// default detector (skipped without ../shared/data or dlib's model).
class DlibOnPhoto : public ::testing::Test {
protected:
    void SetUp() override {
        WRINKLE_REQUIRE_DATA("photos");
        if (!std::filesystem::is_regular_file(defaultLandmarkModelPath()))
            GTEST_SKIP() << "dlib model not installed: " << defaultLandmarkModelPath();
        img = readColorImage(data + "/photos/biden.jpg");
        full = d.detect(img);
        ASSERT_TRUE(full.found()) << full.report();
    }
    DlibLandmarkDetector d;
    cv::Mat img;
    FaceLandmarks full;
};

TEST_F(DlibOnPhoto, ShapeStepOnABoxMatchesItsFullDetection) {
    const FaceLandmarks boxed = d.detectInBox(img, full.faceBox);  // the same box, without the search
    ASSERT_TRUE(boxed.found()) << boxed.report();
    double worst = 0;
    for (int i = 0; i < kNumFaceLandmarks; ++i) worst = std::max(worst, double(cv::norm(boxed.points[i] - full.points[i])));
    EXPECT_LT(worst, 1.5);
    // A box off by 3 % of the face: the points follow the face, not the box.
    cv::Rect2f moved = full.faceBox;
    moved.x += 0.03f * moved.width;
    const FaceLandmarks shifted = d.detectInBox(img, moved);
    ASSERT_TRUE(shifted.found());
    double mean = 0;
    for (int i = 17; i < kNumFaceLandmarks; ++i) mean += cv::norm(shifted.points[i] - full.points[i]) / (kNumFaceLandmarks - 17);
    EXPECT_LT(mean, 0.02 * full.faceWidth()) << mean;
    const FaceLandmarks outside = d.detectInBox(img, cv::Rect2f(-500, -500, 100, 100));
    EXPECT_FALSE(outside.found());
    EXPECT_FALSE(outside.reason.empty());
}

// cascadeLevels: the first 10 of the predictor's 15 levels give nearly the same points (the late
// levels refine by fractions of a pixel), through the model cache and through dlib's own
// deserialization alike; 1 level is visibly coarser.
TEST_F(DlibOnPhoto, FewerCascadeLevelsGiveNearlyTheSamePoints) {
    const FaceLandmarks& ref = full;
    auto meanGap = [&](const FaceLandmarks& f) {
        double m = 0;
        for (int i = 0; i < kNumFaceLandmarks; ++i) m += cv::norm(f.points[i] - ref.points[i]) / kNumFaceLandmarks;
        return m;
    };
    DlibLandmarkOptions o;
    useDlibTrackingOptions(o);
    EXPECT_EQ(o.cascadeLevels, 12);
    o.cascadeLevels = 10;
    DlibLandmarkDetector ten(o);
    const FaceLandmarks t = ten.detectInBox(img, ref.faceBox);
    ASSERT_TRUE(t.found());
    const double gap10 = meanGap(t);
    EXPECT_GT(gap10, 0.0);                      // not the whole cascade
    EXPECT_LT(gap10, 0.01 * ref.faceWidth());  // but nearly its points
    o.useCache = false;                         // dlib's deserialization, cut to 10 levels
    DlibLandmarkDetector tenDlib(o);
    const FaceLandmarks td = tenDlib.detectInBox(img, ref.faceBox);
    ASSERT_TRUE(td.found());
    for (int i = 0; i < kNumFaceLandmarks; ++i) EXPECT_LT(cv::norm(td.points[i] - t.points[i]), 1.01) << i;  // integer pixels
    o.useCache = true;
    o.cascadeLevels = 1;
    DlibLandmarkDetector one(o);
    EXPECT_GT(meanGap(one.detectInBox(img, ref.faceBox)), 2 * gap10);
}

TEST_F(DlibOnPhoto, SearchNearTheFaceAtAReducedScaleFindsTheSameFace) {
    // The face box grown by 15 % per side, searched at the scale that makes the face 90 px wide
    // (RgbLandmarker's periodic search); the landmarks come at full resolution.
    const cv::Rect2f& b = full.faceBox;
    const cv::Rect region(cv::Rect2f(b.x - 0.15f * b.width, b.y - 0.15f * b.height, 1.3f * b.width, 1.3f * b.height));
    const double scale = 90.0 / b.width;
    const FaceLandmarks near = d.detectInRegion(img, region, scale);
    ASSERT_TRUE(near.found()) << near.report();
    EXPECT_EQ(near.facesFound, 1);
    EXPECT_NEAR(near.faceBox.width, b.width, 0.25 * b.width);  // the HOG box, quantized at the lower scale
    EXPECT_TRUE((near.faceBox & b).area() > 0.6 * b.area());
    double mean = 0;
    for (int i = 17; i < kNumFaceLandmarks; ++i) mean += cv::norm(near.points[i] - full.points[i]) / (kNumFaceLandmarks - 17);
    EXPECT_LT(mean, 0.02 * full.faceWidth()) << mean;
    // Nothing to find: a region off the face, or too small at that scale; bad scales throw.
    const FaceLandmarks corner = d.detectInRegion(img, cv::Rect(0, 0, 120, 120), 1.0);
    EXPECT_FALSE(corner.found());
    EXPECT_FALSE(corner.reason.empty());
    const FaceLandmarks tiny = d.detectInRegion(img, region, 0.05);
    EXPECT_FALSE(tiny.found());
    EXPECT_NE(tiny.reason.find("too small"), std::string::npos) << tiny.reason;
    EXPECT_THROW(d.detectInRegion(img, region, 0.0), InvalidInputError);
    EXPECT_THROW(d.detectInRegion(img, region, 1.5), InvalidInputError);
}
#endif
