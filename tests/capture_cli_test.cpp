// face-track run on TUM folders whose images do not match intrinsics.json
// (issues 19 and 20): a smaller depth image of the same camera is tracked with
// the intrinsics scaled and a note; depth and colour of different sizes are
// refused with a message naming the files and both sizes. And the --landmarks
// choice (issue 19): dlib's 2D landmarks by default when the frames have RGB, off
// with a message when they have none, --landmarks none, bad values refused; and
// face-track build-rig's template shapes (on by default, --no-template-shapes); face-track run --lag and --lid-contour.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_support.hpp"
#include "test_support.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/model/ict_rig.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

Rig smallFace() {
    FaceLabOptions fo;
    fo.columns = 61;
    fo.rows = 51;
    return builtinFace(fo);
}

// A rendered 6-frame TUM sequence of smallFace() (640x480, intrinsics.json 640x480) in root/tum.
void writeTum(const fs::path& root, const Rig& rig) {
    TrajectoryOptions to;
    to.frames = 6;
    writeTumSequence((root / "tum").string(), rig, makeTrajectory(rig, to));
}

// writeTum(), then its depth (and with `rgbToo` its colour) images halved to 320x240 in place.
fs::path halvedTum(const std::string& name, bool rgbToo) {
    const fs::path root = test::tempDir(name);
    writeTum(root, smallFace());
    for (const char* sub : {"depth", "rgb"}) {
        if (std::string(sub) == "rgb" && !rgbToo) continue;
        for (const auto& e : fs::directory_iterator(root / "tum" / sub)) {
            const cv::Mat img = cv::imread(e.path().string(), cv::IMREAD_UNCHANGED);
            cv::Mat half;
            cv::resize(img, half, cv::Size(320, 240), 0, 0, cv::INTER_NEAREST);
            cv::imwrite(e.path().string(), half);
        }
    }
    return root;
}

}  // namespace

TEST(CaptureCli, DepthSmallerThanTheIntrinsicsIsTrackedWithTheIntrinsicsScaled) {
    const fs::path root = halvedTum("tum_half", true);
    const test::ChildResult r = test::runChild({test::toolPath("face-track"), "run", "--source", "tum:" + (root / "tum").string(),
                                                "--out", (root / "out").string(), "--no-gltf"},
                                               root, "run");
    EXPECT_EQ(r.signal, 0);
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    for (const char* part : {"note: depth ", "is 320x240 but ", "intrinsics.json is for 640x480", "scaled by 0.5"})
        EXPECT_NE(r.out.find(part), std::string::npos) << part << " missing in:\n" << r.out;
    EXPECT_EQ(r.out.find("note: depth "), r.out.rfind("note: depth ")) << "one note, not one per frame:\n" << r.out;
    EXPECT_NE(r.out.find("6 frames from tum:"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("6 flagged"), std::string::npos) << "no frame tracked at 320x240:\n" << r.out;
    EXPECT_TRUE(fs::is_regular_file(root / "out" / "tracking.csv"));
}

TEST(CaptureCli, DepthAndColourOfDifferentSizesAreRefusedNamingTheFiles) {
    const fs::path root = halvedTum("tum_half_depth", false);  // rgb stays 640x480
    const test::ChildResult r = test::runChild({test::toolPath("face-track"), "run", "--source", "tum:" + (root / "tum").string(),
                                                "--out", (root / "out").string(), "--no-gltf"},
                                               root, "run");
    EXPECT_EQ(r.signal, 0);
    EXPECT_EQ(r.code, 2) << r.out << r.err;  // no frame has usable depth: a failed run, with the reason
    for (const char* part : {"no frame of tum:", "6 of 6", "rgb ", "is 640x480 but depth ", "is 320x240", "sizes differ"})
        EXPECT_NE(r.err.find(part), std::string::npos) << part << " missing in:\n" << r.err;
    std::string err = r.err;
    while (!err.empty() && err.back() == '\n') err.pop_back();
    EXPECT_EQ(err.find('\n'), std::string::npos) << "one error line:\n" << r.err;
    EXPECT_FALSE(fs::exists(root / "out"));  // nothing written
}

TEST(CaptureCli, LandmarksFromRgbByDefaultOffWithAMessageWithoutRgbOrWithNone) {
#if !WRINKLE_HAVE_DLIB
    GTEST_SKIP() << "built without dlib";
#else
    if (!fs::is_regular_file(defaultLandmarkModelPath())) GTEST_SKIP() << "dlib model not installed: " << defaultLandmarkModelPath();
    const fs::path root = test::tempDir("track_landmarks_cli");
    const Rig rig = smallFace();
    writeTum(root, rig);
    writeRigFolder((root / "rig").string(), rig);  // the face as a rig folder: not the procedural "builtin" spec
    const std::string tool = test::toolPath("face-track"), tum = "tum:" + (root / "tum").string();
    auto run = [&](const std::string& out, std::vector<std::string> extra, const std::string& source) {
        std::vector<std::string> argv = {tool, "run", "--source", source, "--out", (root / out).string(), "--no-gltf"};
        argv.insert(argv.end(), extra.begin(), extra.end());
        return test::runChild(argv, root, out);
    };
    // Default (auto) with RGB frames: dlib, said once, counted in the summary.
    test::ChildResult r = run("auto", {"--rig", (root / "rig").string()}, tum);
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("2D landmarks from each RGB frame: dlib"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--landmarks none"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("landmarks on "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" of 6 frames"), std::string::npos) << r.out;
    // --landmarks none: depth alone, no detector.
    r = run("none", {"--rig", (root / "rig").string(), "--landmarks", "none"}, tum);
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_EQ(r.out.find("2D landmarks"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("landmarks on "), std::string::npos) << r.out;
    // The built-in procedural face (the default rig): off by default, with the reason.
    r = run("builtin", {}, tum);
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("2D landmarks off: the built-in face is procedural"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("landmarks on "), std::string::npos) << r.out;
    // ... and on when asked for.
    r = run("builtin_dlib", {"--landmarks", "dlib"}, tum);
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("landmarks on "), std::string::npos) << r.out;
    // Depth only (no rgb.txt): off with a message, tracked on depth, exit 0.
    fs::copy(root / "tum", root / "depth_only", fs::copy_options::recursive);
    fs::remove(root / "depth_only" / "rgb.txt");
    r = run("depth_only_out", {"--rig", (root / "rig").string()}, "tum:" + (root / "depth_only").string());
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("has no RGB image: 2D landmarks off"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("landmarks on "), std::string::npos) << r.out;
    EXPECT_TRUE(fs::is_regular_file(root / "depth_only_out" / "tracking.csv"));
    // Bad values: refused before anything is written.
    r = run("bad", {"--landmarks", "sift"}, tum);
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find("'sift'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(root / "bad"));
    r = run("no_model", {"--landmarks", "dlib:" + (root / "no_such_model.dat").string()}, tum);
    EXPECT_EQ(r.code, 3) << r.out << r.err;
    EXPECT_NE(r.err.find("no_such_model.dat"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(root / "no_model"));
#endif
}

TEST(CaptureCli, BuildRigAddsTheTemplateShapesNoCaptureGaveUnlessAskedNotTo) {
    const fs::path root = test::tempDir("build_rig_template_shapes");
    ScanSetOptions scan;  // three views, one frame each: a quick capture
    scan.yawsDeg = {0.0, -20.0, 20.0};
    scan.pitchesDeg = {0.0, 0.0, 0.0};
    scan.framesPerView = 1;
    const Rig face = builtinFace();
    writeScanSet((root / "captures").string(), face, {"neutral", "smile"}, scan);
    const std::string tool = test::toolPath("face-track");
    auto build = [&](const std::string& out, std::vector<std::string> extra) {
        std::vector<std::string> argv = {tool, "build-rig", "--captures", (root / "captures").string(), "--template",
                                         "builtin", "--out", (root / out).string(), "--no-gltf"};
        argv.insert(argv.end(), extra.begin(), extra.end());
        const test::ChildResult r = test::runChild(argv, root, out);
        EXPECT_EQ(r.code, 0) << r.out << r.err;
        return readRigFolder((root / out).string());
    };
    const Rig filled = build("filled", {});
    ASSERT_EQ(filled.numShapes(), face.numShapes());  // smile captured, the template's other shapes added
    EXPECT_EQ(filled.names.front(), "smile");
    for (const auto& n : face.names) EXPECT_GE(filled.find(n), 0) << n;
    const Rig captured = build("captured", {"--no-template-shapes"});
    EXPECT_EQ(captured.names, std::vector<std::string>{"smile"});
    EXPECT_TRUE(captured.deltas[0].isApprox(filled.deltas[0]));  // the same fit of the captured shape
}

// face-track run --lag N (track/fixed_lag.hpp): every frame is still written, in order, with its
// mesh; the last N frames at the end of the stream. A negative lag is refused.
TEST(CaptureCli, LagWritesEveryFrameInOrderAndRefusesANegativeLag) {
    const fs::path root = test::tempDir("tum_lag");
    writeTum(root, smallFace());
    const test::ChildResult r =
        test::runChild({test::toolPath("face-track"), "run", "--source", "tum:" + (root / "tum").string(), "--out",
                        (root / "out").string(), "--no-gltf", "--landmarks", "none", "--obj", "--lag", "2"},
                       root, "run");
    EXPECT_EQ(r.signal, 0);
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    std::ifstream csv(root / "out" / "tracking.csv");
    std::string line;
    std::getline(csv, line);  // header
    std::vector<long long> index;
    while (std::getline(csv, line)) index.push_back(std::stoll(line.substr(0, line.find(','))));
    ASSERT_EQ(index.size(), 6u);
    for (size_t i = 0; i < index.size(); ++i) EXPECT_EQ(index[i], static_cast<long long>(i));
    int meshes = 0;
    for (const auto& e : fs::directory_iterator(root / "out" / "meshes")) meshes += e.path().extension() == ".obj";
    EXPECT_EQ(meshes, 6);
    const test::ChildResult bad =
        test::runChild({test::toolPath("face-track"), "run", "--source", "tum:" + (root / "tum").string(), "--out",
                        (root / "bad").string(), "--lag", "-1"},
                       root, "bad");
    EXPECT_NE(bad.code, 0);
    EXPECT_NE((bad.out + bad.err).find("--lag"), std::string::npos) << bad.out << bad.err;
}

// face-track run --lid-contour W (TrackerOptions::lidContourWeight, on by default): on a rig whose
// mesh has eye openings (ICT-FaceKit) the summary counts the image columns whose eye holes
// measured the lids, and the weights differ from a run with --lid-contour 0 (the term off, the
// summary says so); a negative weight is refused.
TEST(CaptureCli, LidContourFlagReachesTheTracker) {
    WRINKLE_REQUIRE_DATA("ict-facekit");
    const std::string ict = data + "/ict-facekit";
    const fs::path root = test::tempDir("tum_lid");
    const Rig rig = loadIctRig(ict);
    TrajectoryOptions to;
    to.frames = 4;
    to.shapes = {"eyeSquint_L", "eyeWide_R"};
    writeTumSequence((root / "tum").string(), rig, makeTrajectory(rig, to));
    auto run = [&](const std::string& name, std::vector<std::string> extra) {
        std::vector<std::string> args = {test::toolPath("face-track"), "run", "--rig", "ict:" + ict, "--source",
                                         "tum:" + (root / "tum").string(), "--out", (root / name).string(), "--no-gltf",
                                         "--landmarks", "none"};
        args.insert(args.end(), extra.begin(), extra.end());
        return test::runChild(args, root, name);
    };
    auto weights = [&](const std::string& name) {
        std::ifstream csv(root / name / "tracking.csv");
        std::string line, all;
        std::getline(csv, line);  // header
        while (std::getline(csv, line)) all += line + "\n";
        return all;
    };
    const test::ChildResult on = run("on", {});
    ASSERT_EQ(on.code, 0) << on.out << on.err;
    const size_t at = on.out.find("lid contours ");
    ASSERT_NE(at, std::string::npos) << on.out;
    const int columns = std::atoi(on.out.c_str() + at + 13);
    EXPECT_GT(columns, 5) << on.out;  // both eyes open: about 10-15 columns each at 0.7 m
    const test::ChildResult off = run("off", {"--lid-contour", "0"});
    ASSERT_EQ(off.code, 0) << off.out << off.err;
    EXPECT_NE(off.out.find("lid contours off"), std::string::npos) << off.out;
    EXPECT_NE(weights("on"), weights("off"));
    const test::ChildResult bad = run("bad", {"--lid-contour", "-1"});
    EXPECT_NE(bad.code, 0);
    EXPECT_NE((bad.out + bad.err).find("--lid-contour"), std::string::npos) << bad.out << bad.err;
}
