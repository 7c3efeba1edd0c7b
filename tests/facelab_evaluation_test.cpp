// Ground-truth scoring (facelab/evaluation.hpp) on cases with known answers:
// height comparison statistics, the true height seen through a render, CSV
// round trips of tracked and true weights, rig errors, skin scan geometry.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/facelab/skin_scan.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"

using namespace wrinkle;

TEST(FacelabEvaluation, HeightComparisonKnownNumbers) {
    cv::Mat truth(4, 4, CV_32F, cv::Scalar(0)), synth(4, 4, CV_32F, cv::Scalar(0));
    truth.at<float>(1, 1) = -1.0f;
    truth.at<float>(2, 2) = -0.5f;
    synth = truth * 0.5;
    const HeightComparison c = compareHeights(synth, truth);
    EXPECT_EQ(c.pixels, 16);
    EXPECT_NEAR(c.correlation, 1.0, 1e-9);
    EXPECT_NEAR(c.gain, 2.0, 1e-6);
    EXPECT_NEAR(c.baselineRmseMm, std::sqrt(1.25 / 16), 1e-6);
    EXPECT_NEAR(c.rmseMm, 0.5 * c.baselineRmseMm, 1e-6);
    EXPECT_EQ(c.furrowPixels, 2);
    cv::Mat mask(4, 4, CV_8U, cv::Scalar(0));
    mask.at<uchar>(1, 1) = 255;
    EXPECT_NEAR(compareHeights(synth, truth, mask).furrowCoverage, 0.5, 1e-12);
    EXPECT_THROW(compareHeights(synth, cv::Mat(3, 3, CV_32F)), InvalidInputError);
    EXPECT_THROW(compareHeights(synth, truth, cv::Mat(), 0.0), InvalidInputError);
}

TEST(FacelabEvaluation, TrueHeightThroughARenderMatchesTheField) {
    FaceLabOptions fo;
    fo.columns = 81;
    fo.rows = 67;
    const Rig rig = builtinFace(fo);
    CaptureOptions co;
    co.intrinsics = {1150, 1150, 239.5, 299.5, 480, 600};
    co.wrinkles = std::make_shared<const WrinkleField>(generateWrinkleField(rig.neutral, rig.landmarkVertices));
    const Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.numShapes());
    const CaptureFrame fr = renderCapture(rig, w, frontalHeadPose(rig, 0.55), co);
    const cv::Mat uvHeight = captureWrinkleHeight(rig, w, co);
    ASSERT_FALSE(uvHeight.empty());
    const cv::Mat h = heightInImage(rig.neutral, fr.clean, uvHeight);
    double lo, hi;
    cv::minMaxLoc(h, &lo, &hi);
    double flo, fhi;
    cv::minMaxLoc(uvHeight, &flo, &fhi);
    std::printf("true height in the photo: [%.3f, %.3f] mm, field [%.3f, %.3f] mm\n", lo, hi, flo, fhi);
    EXPECT_LT(lo, 0.5 * flo);  // the deepest furrows are visible
    EXPECT_GE(lo, flo - 1e-4);
    EXPECT_GT(cv::countNonZero(h != 0), 0.9 * fr.clean.coveredPixels);
    // The camera and mesh of the frame reproduce its depth.
    const RenderResult again = render(capturedMesh(rig, w), captureCamera(fr));
    EXPECT_EQ(again.coveredPixels, fr.clean.coveredPixels);
    // The comparison picture has one tile per image.
    const cv::Mat pic = heightComparisonPicture(fr.rgb, h, h * 0.5f);
    EXPECT_EQ(pic.rows, 320);
    EXPECT_THROW(heightInImage(FaceMesh{}, fr.clean, uvHeight), InvalidInputError);
}

TEST(FacelabEvaluation, TrackCsvRoundTripAndErrors) {
    const auto dir = std::filesystem::temp_directory_path() / "wrinkle_eval_test";
    std::filesystem::create_directories(dir);
    {
        std::ofstream t(dir / "tracking.csv");
        t << "frame,timestamp,tx,ty,tz,qw,qx,qy,qz,a,b,status\n"
          << "0,1.0,0,0,0.7,1,0,0,0,0.5,0.0,init\n"
          << "1,1.033333,0,0,0.7,1,0,0,0,0.4,0.2,ok\n"
          << "2,1.066667,0,0,0.7,1,0,0,0,0.0,0.0,held\n";
        std::ofstream w(dir / "weights.csv");
        w << "timestamp,b,a,c\n1.000000,0.0,0.5,0.1\n1.033333,0.1,0.5,0.0\n1.066667,0.9,0.9,0.9\n";
        std::ofstream g(dir / "groundtruth.txt");
        g << "# ts tx ty tz qx qy qz qw\n1.000000 0 0 0.701 0 0 0 1\n1.033333 0 0 0.7 0 0 0 1\n1.066667 0 0 0.7 0 0 0 1\n";
    }
    const WeightTrack tracked = readTrackingCsv((dir / "tracking.csv").string());
    const WeightTrack truth = readSequenceTruth(dir.string());
    ASSERT_EQ(tracked.names.size(), 2u);
    ASSERT_EQ(truth.poses.size(), 3u);
    const TrackComparison c = compareTracks(tracked, truth);
    EXPECT_EQ(c.frames, 2);  // the held frame is left out
    EXPECT_EQ(c.shapes, 2);
    EXPECT_NEAR(c.meanAbsWeight, (0.0 + 0.0 + 0.1 + 0.1) / 4, 1e-9);
    EXPECT_NEAR(c.baselineMeanAbsWeight, (0.5 + 0.0 + 0.5 + 0.1) / 4, 1e-9);
    EXPECT_NEAR(c.maxTranslationMm, 1.0, 1e-6);
    EXPECT_EQ(compareTracks(tracked, truth, 1e-3, false).frames, 3);
    {
        std::ofstream bad(dir / "bad.csv");
        bad << "frame,timestamp,tx\n";
    }
    EXPECT_THROW(readTrackingCsv((dir / "bad.csv").string()), InvalidInputError);
    EXPECT_THROW(readTrackingCsv((dir / "missing.csv").string()), IoError);
    std::filesystem::remove_all(dir);
}

TEST(FacelabEvaluation, RigComparisonIsZeroForTheTruthAndSeesAnOffset) {
    FaceLabOptions fo;
    fo.columns = 61;
    fo.rows = 51;
    const Rig truth = builtinFace(fo);
    EXPECT_NEAR(compareRigs(truth, truth).worstMeanMm, 0.0, 1e-9);
    Rig moved = truth;
    moved.neutral.vertices.col(2).array() += 2.0;  // 2 mm along z: removed by the alignment
    moved.deltas[0].col(1).array() += 1.0;         // shape 0 off by 1 mm
    const RigComparison aligned = compareRigs(moved, truth);
    EXPECT_NEAR(aligned.shapes[0].second.meanMm, 0.0, 1e-6);
    EXPECT_NEAR(aligned.shapes[1].second.meanMm, 1.0, 1e-6);
    EXPECT_NEAR(compareRigs(moved, truth, false).shapes[0].second.meanMm, 2.0, 1e-6);
}

TEST(FacelabEvaluation, SkinScanDisplacesTheSheetByThePatchHeight) {
    SkinPatchOptions po;
    po.size = 64;
    const SkinPatch p = makeSkinPatch(po);
    const SkinScan s = makeSkinScan(p);
    ASSERT_EQ(s.detail.numVertices(), 64 * 64);
    ASSERT_TRUE(s.detail.hasUvs());
    double maxErr = 0;
    for (int v = 0; v < s.detail.numVertices(); ++v) {
        const double d = (s.detail.vertices.row(v) - s.smooth.vertices.row(v)).norm();
        maxErr = std::max(maxErr, std::abs(d - std::abs(p.heightMm.at<float>(v / 64, v % 64))));
    }
    EXPECT_LT(maxErr, 1e-5);
    // Outward normals (+z at the centre), counter-clockwise triangles.
    EXPECT_GT(s.smooth.normals(32 * 64 + 32, 2), 0.99);
}

TEST(FacelabEvaluation, CaptureWritesWhatRunNeedsAndCompareScoresIt) {
    const auto dir = test::tempDir("facelab_compare_cli");
    const std::string fl = test::toolPath("facelab");
    const std::string photo = (dir / "photo").string();
    ASSERT_EQ(std::system((fl + " capture --rig builtin --mode frame --wrinkles --weights browRaiser=0.8 --width 240 "
                                "--height 300 --focal 575 --out " + photo + " > /dev/null").c_str()), 0);
    for (const char* f : {"rgb.png", "camera.json", "mesh.obj", "landmark_vertices.json", "true_height.exr"})
        EXPECT_TRUE(std::filesystem::exists(dir / "photo" / f)) << f;
    const Camera cam = cameraFromJson(readJson(photo + "/camera.json"));
    EXPECT_EQ(cam.intrinsics.width, 240);
    EXPECT_EQ(cam.intrinsics.fx, 575);
    // The truth against itself: correlation 1, RMSE 0; written as JSON.
    const std::string report = (dir / "score.json").string();
    ASSERT_EQ(std::system((fl + " compare --height " + photo + "/true_height.exr --true-height " + photo +
                           "/true_height.exr --report " + report + " > /dev/null").c_str()), 0);
    const nlohmann::json j = readJson(report);
    EXPECT_NEAR(j["height"]["correlation"].get<double>(), 1.0, 1e-6);
    EXPECT_NEAR(j["height"]["rmseMm"].get<double>(), 0.0, 1e-9);
    // The picture: photo | true | synthesized tiles, --picture-height px tall (default 320).
    for (const int tile : {0, 200}) {
        const std::string pic = (dir / ("pic" + std::to_string(tile) + ".png")).string();
        ASSERT_EQ(std::system((fl + " compare --height " + photo + "/true_height.exr --true-height " + photo +
                               "/true_height.exr --picture " + pic + " --photo " + photo + "/rgb.png" +
                               (tile ? " --picture-height " + std::to_string(tile) : std::string()) + " > /dev/null")
                                  .c_str()),
                  0);
        const cv::Mat img = readColorImage(pic);
        EXPECT_EQ(img.rows, tile ? tile : 320) << pic;
        EXPECT_GT(img.cols, img.rows) << pic;  // three portrait tiles side by side
    }
    EXPECT_EQ(WEXITSTATUS(std::system((fl + " compare --height " + photo + "/true_height.exr --true-height " + photo +
                                       "/true_height.exr --picture x.png --photo " + photo +
                                       "/rgb.png --picture-height 8 2> /dev/null").c_str())),
              2);
    // Nothing to compare, or half a pair: exit 2.
    EXPECT_EQ(WEXITSTATUS(std::system((fl + " compare 2> /dev/null").c_str())), 2);
    EXPECT_EQ(WEXITSTATUS(std::system((fl + " compare --height x.exr 2> /dev/null").c_str())), 2);
    std::filesystem::remove_all(dir);
}

TEST(FacelabEvaluation, TrajectoryMovesOnlyTheNamedShapes) {
    FaceLabOptions fo;
    fo.columns = 41;
    fo.rows = 31;
    const Rig rig = builtinFace(fo);
    TrajectoryOptions to;
    to.frames = 60;
    to.shapes = {"smile", "mouthOpen"};
    const Trajectory tr = makeTrajectory(rig, to);
    Eigen::VectorXd peak = Eigen::VectorXd::Zero(rig.numShapes());
    for (const auto& w : tr.weights) peak = peak.cwiseMax(w);
    EXPECT_GT(peak[rig.find("smile")], 0.1);
    EXPECT_GT(peak[rig.find("mouthOpen")], 0.1);
    EXPECT_DOUBLE_EQ(peak.sum(), peak[rig.find("smile")] + peak[rig.find("mouthOpen")]);
    to.shapes = {"noSuchShape"};
    EXPECT_THROW(makeTrajectory(rig, to), InvalidInputError);
}
