// Face lab: the built-in rig, wrinkle ground truth, skin patches, captures and
// TUM folders carry consistent ground truth; the ICT rig loads (skips without data).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/ict_rig.hpp"
#include "wrinkle/facelab/photo_look.hpp"
#include "wrinkle/facelab/skin_patch.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/model/default_data.hpp"

using namespace wrinkle;

namespace {
const Rig& face() {
    static const Rig rig = builtinFace();
    return rig;
}
Eigen::VectorXd weightsOf(const Rig& rig, const std::string& name, double w) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(rig.numShapes());
    v[rig.find(name)] = w;
    return v;
}
}  // namespace

TEST(BuiltinFace, SizeLandmarksAndShapes) {
    const Rig& rig = face();
    EXPECT_GE(rig.numVertices(), 20000);
    EXPECT_TRUE(rig.neutral.hasUvs());
    EXPECT_EQ(rig.neutral.units, "mm");
    ASSERT_EQ(rig.landmarkVertices.size(), 68u);
    EXPECT_EQ(std::set<int>(rig.landmarkVertices.begin(), rig.landmarkVertices.end()).size(), 68u);
    for (const char* n : {"smile", "browLower", "browRaiser", "jawLeft", "jawRight", "jawForward", "mouthLeft", "mouthRight",
                          "mouthOpen", "cheekBlow", "lipFunnel", "lipPucker", "grin", "chinRaiser"})
        EXPECT_GE(rig.find(n), 0) << n;
    ASSERT_GE(rig.numShapes(), 10);
    for (int k = 0; k < rig.numShapes(); ++k) EXPECT_GT(rig.deltas[k].rowwise().norm().maxCoeff(), 2.0) << rig.names[k];
    ASSERT_FALSE(rig.rigidVertices.empty());
    for (int k = 0; k < rig.numShapes(); ++k)
        for (int i : rig.rigidVertices) ASSERT_EQ(rig.deltas[k].row(i).norm(), 0.0);
    const Rig metres = builtinFace(FaceLabOptions{"m"});
    EXPECT_NEAR((metres.neutral.vertices * 1000.0 - rig.neutral.vertices).cwiseAbs().maxCoeff(), 0.0, 1e-9);
    EXPECT_THROW(builtinFace(FaceLabOptions{"inch"}), InvalidInputError);
}

TEST(BuiltinFace, LandmarksSitWhereIbugPutsThem) {
    const Rig& rig = face();
    auto P = [&](int k) { return Eigen::Vector3d(rig.neutral.vertices.row(rig.landmarkVertices[k])); };
    for (int k = 0; k < 68; ++k) EXPECT_LE(P(k).z(), P(30).z() + 1e-9) << k;  // nose tip is the front-most
    EXPECT_LT(P(36).x(), P(39).x());  // right eye (image left): outer corner left of inner
    EXPECT_LT(P(39).x(), P(42).x());
    EXPECT_LT(P(42).x(), P(45).x());
    EXPECT_LT(P(48).x(), P(54).x());
    for (int k = 0; k < 68; ++k) EXPECT_GE(P(k).y(), P(8).y() - 1e-9) << k;  // chin is the lowest
    EXPECT_GT(P(19).y(), P(37).y());  // brows above eyes
    EXPECT_GT(P(33).y(), P(51).y());  // nose above mouth
    EXPECT_LT(P(0).x(), -50.0);       // jaw contour starts on the subject's right
    EXPECT_GT(P(16).x(), 50.0);
}

TEST(BuiltinFace, ExpressionsDeformTheRightParts) {
    const Rig& rig = face();
    auto moved = [&](const std::string& n, int lm) {
        return Eigen::Vector3d(rig.deltas[rig.find(n)].row(rig.landmarkVertices[lm]));
    };
    EXPECT_LT(moved("mouthOpen", 8).y(), -10.0);  // chin drops
    EXPECT_LT(moved("mouthOpen", 51).norm(), 1.0);  // upper lip stays
    EXPECT_GT(moved("smile", 48).y(), 3.0);       // mouth corners rise
    EXPECT_LT(moved("smile", 48).x(), -2.0);      // and widen
    EXPECT_GT(moved("smile", 54).x(), 2.0);
    EXPECT_LT(moved("browLower", 19).y(), -2.0);
    EXPECT_GT(moved("browRaiser", 19).y(), 2.0);
    EXPECT_GT(moved("jawLeft", 8).x(), 5.0);
    EXPECT_LT(moved("jawRight", 8).x(), -5.0);
    EXPECT_GT(moved("jawForward", 8).z(), 4.0);
    EXPECT_GT(moved("lipPucker", 51).z(), 4.0);
    EXPECT_GT(moved("lipPucker", 48).x(), 2.0);  // corners move in
    EXPECT_GT(moved("chinRaiser", 8).y(), 2.0);
}

TEST(WrinkleFieldTest, FurrowsMatchTheirRecords) {
    const Rig& rig = face();
    WrinkleFieldOptions o;
    o.size = 512;
    o.poreAmplitudeMm = 0.0;
    const WrinkleField wf = generateWrinkleField(rig.neutral, rig.landmarkVertices, o);
    EXPECT_EQ(wf.wrinkles.size(), 4u + 6u + 2u + 2u);
    EXPECT_EQ(wf.regions.size(), 4u);
    EXPECT_GT(wf.mmPerPixelU, 0.2);
    EXPECT_LT(wf.mmPerPixelU, 1.5);
    double minH, maxH;
    cv::minMaxLoc(wf.heightMm, &minH, &maxH);
    EXPECT_LE(maxH, 0.0);
    EXPECT_GE(minH, -o.maxDepthMm - 1e-6);
    for (const Wrinkle& w : wf.wrinkles) {
        EXPECT_GE(w.depthMm, o.minDepthMm);
        EXPECT_LE(w.depthMm, o.maxDepthMm);
        EXPECT_GE(w.widthMm, o.minWidthMm);
        EXPECT_LE(w.widthMm, o.maxWidthMm);
        // Mid-length, the furrow is at (nearly) full depth on its centre line.
        const Eigen::Vector2d mid = w.polyline[w.polyline.size() / 2];
        const float h = wf.heightMm.at<float>(int(std::lround(mid.y())), int(std::lround(mid.x())));
        EXPECT_LT(h, -0.6 * w.depthMm) << toString(w.family);
        EXPECT_TRUE(cv::Rect(0, 0, o.size, o.size).contains(cv::Point(int(mid.x()), int(mid.y()))));
    }
    // Families sit where the landmarks say: forehead above the brows, nasolabial below the nose.
    auto uvRow = [&](int lm) {
        const int v = rig.landmarkVertices[lm];
        return (1.0 - rig.neutral.uvs(v, 1)) * o.size;  // builtin: uv index == vertex index
    };
    for (const auto& r : wf.regions) {
        if (r.family == WrinkleFamily::Forehead) {
            EXPECT_LT(r.box.br().y, uvRow(19));
        }
        if (r.family == WrinkleFamily::Nasolabial) {
            EXPECT_GT(r.box.y, uvRow(30));
        }
    }
    // Activation: a smile scales crow's feet and nasolabial folds, not the forehead.
    const Eigen::Vector4d a = wrinkleActivation(rig.names, weightsOf(rig, "smile", 1.0), 0.25);
    EXPECT_DOUBLE_EQ(a[0], 0.25);
    EXPECT_DOUBLE_EQ(a[1], 1.0);
    EXPECT_DOUBLE_EQ(a[3], 1.0);
    // Same seed, same field.
    const WrinkleField again = generateWrinkleField(rig.neutral, rig.landmarkVertices, o);
    EXPECT_EQ(cv::norm(wf.heightMm, again.heightMm, cv::NORM_INF), 0.0);
}

TEST(SkinPatchTest, GradientPhotoAndRecordsAreConsistent) {
    SkinPatchOptions o;
    o.size = 256;
    o.seed = 4;
    const SkinPatch p = makeSkinPatch(o);
    ASSERT_EQ(p.heightMm.size(), cv::Size(256, 256));
    EXPECT_EQ(p.wrinkles.size(), 6u);
    for (int y = 1; y < 255; y += 17)
        for (int x = 1; x < 255; x += 13) {
            const cv::Vec2f g = p.gradient.at<cv::Vec2f>(y, x);
            EXPECT_NEAR(g[0], (p.heightMm.at<float>(y, x + 1) - p.heightMm.at<float>(y, x - 1)) / (2 * o.mmPerPixel), 1e-5);
            EXPECT_NEAR(g[1], (p.heightMm.at<float>(y + 1, x) - p.heightMm.at<float>(y - 1, x)) / (2 * o.mmPerPixel), 1e-5);
            const Eigen::Vector3d n = Eigen::Vector3d(-g[0], -g[1], 1).normalized();
            const double shade = o.ambient + o.diffuse * std::max(0.0, n.dot(o.towardLight.normalized()));
            EXPECT_NEAR(p.photo.at<cv::Vec3b>(y, x)[2], 255 * o.skinTone[2] * shade, 1.0);
        }
    double lo, hi;
    cv::minMaxLoc(p.heightMm, &lo, &hi);
    EXPECT_LT(lo, -o.minDepthMm * 0.5);
    EXPECT_GT(lo, -o.maxDepthMm - 0.1);
    EXPECT_GT(cv::countNonZero(p.mask), 100);
    o.towardLight = Eigen::Vector3d(0, 0, -1);
    EXPECT_THROW(makeSkinPatch(o), InvalidInputError);
}

TEST(Capture, CleanDepthBackProjectsOntoTheMesh) {
    const Rig& rig = face();
    CaptureOptions co;
    co.depthNoise = co.rgbNoise = false;
    const Eigen::VectorXd w = weightsOf(rig, "smile", 0.7);
    const Pose pose = frontalHeadPose(rig, 0.7, 12.0, -5.0, 3.0);
    const CaptureFrame fr = renderCapture(rig, w, pose, co, 1);
    const RenderResult& r = fr.clean;
    EXPECT_GT(r.coveredPixels, 10000);  // ~110 x 165 px face at 0.7 m
    double maxErr = 0;
    int n = 0;
    for (int y = 0; y < 480; y += 3)
        for (int x = 0; x < 640; x += 3) {
            const int f = r.triangleId.at<int>(y, x);
            if (f < 0) continue;
            const cv::Vec3f b = r.barycentric.at<cv::Vec3f>(y, x);
            Eigen::Vector3d q = Eigen::Vector3d::Zero();
            for (int k = 0; k < 3; ++k) q += b[k] * fr.cameraVertices.row(rig.neutral.triangles(f, k)).transpose();
            const Eigen::Vector3d p = fr.intrinsics.unproject(x, y, r.depth.at<float>(y, x));
            maxErr = std::max(maxErr, (p - q).norm());
            ++n;
        }
    EXPECT_GT(n, 1000);
    EXPECT_LT(maxErr, 1e-5);  // metres: exact up to float depth
    // Visible landmarks project onto their own vertex's depth.
    int visible = 0;
    for (size_t k = 0; k < fr.landmarks.size(); ++k) {
        if (!fr.landmarkVisible[k]) continue;
        ++visible;
        const double z = fr.cameraVertices(rig.landmarkVertices[k], 2);
        const float zb = r.depth.at<float>(int(std::lround(fr.landmarks[k].y())), int(std::lround(fr.landmarks[k].x())));
        EXPECT_NEAR(zb, z, k < 17 ? 15e-3 : 4e-3) << k;  // the jaw contour lies on steep slopes
    }
    EXPECT_GE(visible, 60);
    // The head centre is at the requested distance.
    const Eigen::Vector3d lo = rig.neutral.vertices.colwise().minCoeff(), hi = rig.neutral.vertices.colwise().maxCoeff();
    EXPECT_NEAR((pose * (0.5e-3 * (lo + hi))).z(), 0.7, 1e-9);
}

TEST(Capture, NoisyDepthStaysWithinTheNoiseModel) {
    const Rig& rig = face();
    CaptureOptions co;
    const CaptureFrame fr = renderCapture(rig, Eigen::VectorXd::Zero(rig.numShapes()), frontalHeadPose(rig, 0.8), co, 3);
    double s = 0, s2 = 0, model = 0;
    int n = 0, outliers = 0;
    for (int y = 0; y < 480; ++y)
        for (int x = 0; x < 640; ++x) {
            const float zc = fr.clean.depth.at<float>(y, x), zn = fr.depth.at<float>(y, x);
            if (zc <= 0 || zn <= 0) continue;
            const cv::Vec3f nn = fr.clean.normals.at<cv::Vec3f>(y, x);
            const Eigen::Vector3d ray = fr.intrinsics.unproject(x, y, 1).normalized();
            const double theta = std::acos(std::min(1.0, std::abs(ray.dot(Eigen::Vector3d(nn[0], nn[1], nn[2])))));
            const double sigma = kinectAxialSigma(zc, theta, co.noise);
            const double e = zn - zc;
            if (std::abs(e) > 5 * sigma + kinectQuantStep(zc)) ++outliers;
            s += e / sigma, s2 += (e / sigma) * (e / sigma), model += sigma, ++n;
        }
    ASSERT_GT(n, 8000);
    const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
    EXPECT_LT(std::abs(mean), 0.05);  // unbiased
    EXPECT_NEAR(sd, 1.0, 0.1);        // normalized error has unit spread
    EXPECT_LT(outliers, n / 1000);
    // Frames differ by seed, and the silhouette lost some pixels.
    EXPECT_LT(cv::countNonZero(fr.depth), cv::countNonZero(fr.clean.depth));
}

TEST(Capture, WrinklesShadeWithTheExpression) {
    const Rig& rig = face();
    CaptureOptions co;
    co.depthNoise = co.rgbNoise = false;
    WrinkleFieldOptions wo;
    wo.size = 512;
    co.wrinkles = std::make_shared<const WrinkleField>(generateWrinkleField(rig.neutral, rig.landmarkVertices, wo));
    const Pose pose = frontalHeadPose(rig, 0.5);
    const Eigen::VectorXd rest = Eigen::VectorXd::Zero(rig.numShapes());
    const CaptureFrame a = renderCapture(rig, rest, pose, co), b = renderCapture(rig, weightsOf(rig, "browRaiser", 1.0), pose, co);
    co.wrinkles.reset();
    const CaptureFrame plain = renderCapture(rig, rest, pose, co);
    // Forehead band (above the brow landmarks): raising the brows deepens the lines.
    const int browRow = int(a.landmarks[19].y()), x0 = int(a.landmarks[19].x()), x1 = int(a.landmarks[24].x());
    const cv::Rect band(x0, browRow - 40, x1 - x0, 30);
    cv::Mat g0, ga, gb;
    cv::extractChannel(plain.rgb(band), g0, 2);
    cv::extractChannel(a.rgb(band), ga, 2);
    cv::extractChannel(b.clean.rgb(band), gb, 2);
    const double dRest = cv::norm(ga, g0, cv::NORM_L1), dRaised = cv::norm(gb, g0, cv::NORM_L1);
    EXPECT_GT(dRest, 0.0);
    EXPECT_GT(dRaised, 0.0);
    // The brow raiser also moves the skin, so compare the wrinkle-free render of the same pose.
    co.wrinkles.reset();
    const CaptureFrame raisedPlain = renderCapture(rig, weightsOf(rig, "browRaiser", 1.0), pose, co);
    cv::Mat gp;
    cv::extractChannel(raisedPlain.rgb(band), gp, 2);
    EXPECT_GT(cv::norm(gb, gp, cv::NORM_L1), 2.0 * dRest);
}

// The harder render breaks a one-albedo Lambertian model in the ways it claims: a grey
// background, redder lips and darker brows than the cheeks, highlights, noise; deterministic.
TEST(PhotoLook, VariesAlbedoAddsHighlightsBackgroundAndNoise) {
    const Rig& rig = face();
    CaptureOptions co;
    co.depthNoise = co.rgbNoise = false;
    const CaptureFrame fr = renderCapture(rig, Eigen::VectorXd::Zero(rig.numShapes()), frontalHeadPose(rig, 0.5), co, 1);
    ASSERT_EQ(fr.landmarks.size(), 68u);
    const cv::Mat a = renderPhotoLook(fr, {}, 3), b = renderPhotoLook(fr, {}, 3), c = renderPhotoLook(fr, {}, 4);
    ASSERT_EQ(a.type(), CV_8UC3);
    ASSERT_EQ(a.size(), fr.clean.depth.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(a, c, cv::NORM_L1) / double(a.total()), 1.0);  // other noise, blotches, background
    const cv::Mat face = fr.clean.depth > 0, background = fr.clean.depth <= 0;
    EXPECT_GT(cv::mean(a, background)[1], 60.0);  // grey, not black
    // mean BGR in a small disc around a point
    auto at = [&](const cv::Mat& img, const Eigen::Vector2d& p) {
        cv::Mat disc = cv::Mat::zeros(img.size(), CV_8U);
        cv::circle(disc, cv::Point(int(p.x()), int(p.y())), 3, cv::Scalar(255), -1);
        return cv::mean(img, disc & face);
    };
    const auto& lm = fr.landmarks;
    const Eigen::Vector2d lips = 0.5 * (lm[51] + lm[57]), cheek = 0.5 * (lm[3] + lm[31]), brow = lm[19] - 0.08 * (lm[27] - lm[33]),
                          forehead = lm[19] + 0.6 * (lm[27] - lm[33]);
    const cv::Scalar lipColour = at(a, lips), cheekColour = at(a, cheek);
    EXPECT_GT(lipColour[2] / lipColour[1], 1.1 * cheekColour[2] / cheekColour[1]);  // red over green
    PhotoLookOptions flat;  // no highlights, no blotches: the brows alone darken the skin
    flat.specular = flat.specularOily = flat.blotches = 0;
    flat.readNoise = flat.shotNoise = 0;
    const cv::Mat f = renderPhotoLook(fr, flat, 3);
    EXPECT_LT(at(f, brow)[1], 0.8 * at(f, forehead)[1]);
    // highlights brighten the face's brightest pixels (forehead, nose)
    double maxFlat = 0, maxShiny = 0;
    PhotoLookOptions shiny = flat;
    shiny.specular = 0.1;
    shiny.specularOily = 0.45;
    cv::Mat gf, gs;
    cv::cvtColor(f, gf, cv::COLOR_BGR2GRAY);
    cv::cvtColor(renderPhotoLook(fr, shiny, 3), gs, cv::COLOR_BGR2GRAY);
    cv::minMaxLoc(gf, nullptr, &maxFlat, nullptr, nullptr, face);
    cv::minMaxLoc(gs, nullptr, &maxShiny, nullptr, nullptr, face);
    EXPECT_GT(maxShiny, maxFlat + 15);
    // sensor noise: neighbouring background pixels differ in the noisy image, hardly in the clean one
    cv::Mat dx;
    cv::absdiff(a.colRange(1, 40).rowRange(0, 40), a.colRange(0, 39).rowRange(0, 40), dx);
    EXPECT_GT(cv::mean(dx)[1], 1.0);
    EXPECT_THROW(renderPhotoLook(CaptureFrame{}), InvalidInputError);
}

TEST(Capture, TumSequenceRoundTrip) {
    const Rig& rig = face();
    TrajectoryOptions to;
    to.frames = 3;
    const Trajectory tr = makeTrajectory(rig, to);
    ASSERT_EQ(tr.weights.size(), 3u);
    for (const auto& w : tr.weights) EXPECT_LE(w.maxCoeff(), to.maxWeight + 1e-12);
    const auto dir = test::tempDir("facelab_tum");
    CaptureOptions co;
    writeTumSequence(dir.string(), rig, tr, co, 9);
    for (const char* f : {"rgb.txt", "depth.txt", "groundtruth.txt", "weights.csv", "landmarks.csv", "capture.json"})
        EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
    std::ifstream gt(dir / "groundtruth.txt");
    std::string line;
    int rows = 0;
    while (std::getline(gt, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ss(line);
        double t, tx, ty, tz, qx, qy, qz, qw;
        ss >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw;
        ASSERT_TRUE(ss) << line;
        const Eigen::Quaterniond q(qw, qx, qy, qz);
        EXPECT_LT((q.toRotationMatrix() - tr.headPoses[rows].linear()).norm(), 1e-6);
        EXPECT_NEAR(tz, tr.headPoses[rows].translation().z(), 1e-7);
        EXPECT_NEAR(t, tr.timestamps[rows], 1e-6);
        ++rows;
    }
    EXPECT_EQ(rows, 3);
    // Depth PNG (5000 per metre) equals the frame's noisy depth to 0.2 mm.
    char name[64];
    std::snprintf(name, sizeof name, "depth/%.6f.png", tr.timestamps[1]);
    const cv::Mat d = readDepthPng((dir / name).string(), 0.2);
    const CaptureFrame fr = renderCapture(rig, tr.weights[1], tr.headPoses[1], co, 9 + 1);
    EXPECT_LE(cv::norm(d, fr.depth, cv::NORM_INF), 0.0001 + 1e-6);
    std::filesystem::remove_all(dir);
}

TEST(Capture, ScanSetWritesOneFolderPerExpression) {
    FaceLabOptions small;
    small.columns = 61;
    small.rows = 51;
    const Rig rig = builtinFace(small);
    ScanSetOptions so;
    so.yawsDeg = {0, 20};
    so.pitchesDeg = {0, 0};
    so.framesPerView = 1;
    const auto dir = test::tempDir("facelab_scans");
    writeScanSet(dir.string(), rig, {"neutral", "smile"}, so);
    EXPECT_TRUE(std::filesystem::exists(dir / "neutral" / "groundtruth.txt"));
    EXPECT_TRUE(std::filesystem::exists(dir / "smile" / "rgb.txt"));
    EXPECT_THROW(writeScanSet(dir.string(), rig, {"nope"}, so), InvalidInputError);
    std::filesystem::remove_all(dir);
}

TEST(IctRig, LoadsAndMixesIdentities) {
    WRINKLE_REQUIRE_DATA("ict-facekit");
    const std::string dir = data + "/ict-facekit";
    const Rig rig = loadIctRig(dir);
    EXPECT_EQ(rig.numVertices(), 9409);
    EXPECT_EQ(rig.numShapes(), 57);
    EXPECT_EQ(rig.neutral.units, "cm");
    EXPECT_EQ(rig.landmarkVertices.size(), 68u);
    ASSERT_GE(rig.find("jawOpen"), 0);
    EXPECT_GT(rig.deltas[rig.find("jawOpen")].rowwise().norm().maxCoeff(), 0.5);  // cm
    const Eigen::VectorXd c = Eigen::VectorXd::Constant(3, 0.5);
    const Rig other = mixIdentity(rig, dir, c);
    EXPECT_GT((other.neutral.vertices - rig.neutral.vertices).rowwise().norm().maxCoeff(), 0.1);
    EXPECT_THROW(mixIdentity(rig, dir, Eigen::VectorXd::Ones(11)), InvalidInputError);
    const CaptureFrame fr = renderCapture(rig, weightsOf(rig, "jawOpen", 0.8), frontalHeadPose(rig, 0.7), {}, 2);
    EXPECT_GT(fr.clean.coveredPixels, 10000);
    int visible = 0;
    for (bool v : fr.landmarkVisible) visible += v;
    EXPECT_GE(visible, 50);
    const WrinkleField wf = generateWrinkleField(rig.neutral, rig.landmarkVertices, WrinkleFieldOptions{512});
    EXPECT_GE(wf.wrinkles.size(), 10u);
}

TEST(FacelabCli, WritesCasesAndRejectsBadInput) {
    const std::string tool = test::toolPath("facelab");
    if (!std::filesystem::exists(tool)) GTEST_SKIP() << "facelab tool not built";
    const auto dir = test::tempDir("facelab_cli");
    const std::string d = dir.string();
    EXPECT_EQ(std::system((tool + " patch --size 128 -o " + d + "/patch > /dev/null").c_str()), 0);
    for (const char* f : {"height.exr", "gradient.exr", "photo.png", "mask.png", "truth.json", "preview.png"})
        EXPECT_TRUE(std::filesystem::exists(dir / "patch" / f)) << f;
    EXPECT_EQ(std::system((tool + " capture --mode sequence --frames 2 -o " + d + "/seq > /dev/null").c_str()), 0);
    EXPECT_TRUE(std::filesystem::exists(dir / "seq" / "groundtruth.txt"));
    EXPECT_EQ(std::system((tool + " capture --weights smile=0.5 --wrinkles -o " + d + "/frame > /dev/null").c_str()), 0);
    EXPECT_TRUE(std::filesystem::exists(dir / "frame" / "preview.png"));
    // Unknown shape name: bad input (exit 2), nothing written.
    const int rc = std::system((tool + " capture --weights nope=1 -o " + d + "/bad 2> /dev/null").c_str());
    EXPECT_EQ(WEXITSTATUS(rc), 2);
    EXPECT_FALSE(std::filesystem::exists(dir / "bad" / "rgb.png"));
    std::filesystem::remove_all(dir);
}

// The ICT mesh has openings where the eyeballs sit: the photo look fills them with an eyeball
// (light sclera, dark iris and pupil) instead of letting the background show through, and
// leaves every other pixel as it was.
TEST(PhotoLook, FillsTheMeshsEyeOpeningsWithEyeballs) {
    const FaceModel model = loadDefaultFaceModel();
    CaptureOptions co;
    co.depthNoise = co.rgbNoise = false;
    const CaptureFrame fr =
        renderCapture(model.rig, Eigen::VectorXd::Zero(model.rig.numShapes()), frontalHeadPose(model.rig, 0.5), co, 1);
    ASSERT_EQ(fr.landmarks.size(), 68u);
    PhotoLookOptions o;
    o.readNoise = o.shotNoise = 0;
    const cv::Mat filled = renderPhotoLook(fr, o, 3);
    o.fillHoles = false;
    const cv::Mat open = renderPhotoLook(fr, o, 3);
    const cv::Mat none = fr.clean.depth <= 0;
    for (int side = 0; side < 2; ++side) {
        std::vector<cv::Point> eye;
        cv::Point2d centre(0, 0);
        for (int i = 36 + 6 * side; i < 42 + 6 * side; ++i) {
            eye.emplace_back(int(std::lround(fr.landmarks[size_t(i)].x())),
                             int(std::lround(fr.landmarks[size_t(i)].y())));
            centre += cv::Point2d(fr.landmarks[size_t(i)].x(), fr.landmarks[size_t(i)].y()) / 6.0;
        }
        const double width = cv::norm(eye[0] - eye[3]);
        cv::Mat inEye = cv::Mat::zeros(none.size(), CV_8U), iris = inEye.clone();
        cv::fillPoly(inEye, std::vector<std::vector<cv::Point>>{eye}, cv::Scalar(255));
        cv::circle(iris, cv::Point(int(std::lround(centre.x)), int(std::lround(centre.y))), int(0.15 * width),
                   cv::Scalar(255), -1);
        const cv::Mat hole = inEye & none, irisHole = hole & iris, sclera = hole & ~iris;
        ASSERT_GT(cv::countNonZero(irisHole), 10) << "eye " << side << ": the mesh has no opening at its centre";
        ASSERT_GT(cv::countNonZero(sclera), 10);
        // unfilled: the background's grey through the opening; filled: a dark iris in a light sclera
        EXPECT_NEAR(cv::mean(open, irisHole)[1], cv::mean(open, none & ~inEye)[1], 25.0);
        EXPECT_LT(cv::mean(filled, irisHole)[1], 0.5 * cv::mean(filled, sclera)[1]) << "eye " << side;
        EXPECT_GT(cv::norm(filled, open, cv::NORM_L1, irisHole) / cv::countNonZero(irisHole), 30.0);
    }
    // nothing else changes: the skin and the background outside the head
    cv::Mat diff;
    cv::absdiff(filled, open, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero(diff & (fr.clean.depth > 0)), 0);
    // the outside background: connected to the image's border (its corner)
    EXPECT_EQ(diff.at<uchar>(0, 0), 0);
    EXPECT_EQ(cv::countNonZero(diff), cv::countNonZero(diff & none));
}
