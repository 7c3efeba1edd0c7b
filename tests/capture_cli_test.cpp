// face-track run on TUM folders whose images do not match intrinsics.json
// (issues 19 and 20): a smaller depth image of the same camera is tracked with
// the intrinsics scaled and a note; depth and colour of different sizes are
// refused with a message naming the files and both sizes.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_support.hpp"
#include "test_support.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

// A rendered 6-frame TUM sequence (640x480, intrinsics.json 640x480), then its
// depth (and with `rgbToo` its colour) images halved to 320x240 in place.
fs::path halvedTum(const std::string& name, bool rgbToo) {
    const fs::path root = test::tempDir(name);
    FaceLabOptions fo;
    fo.columns = 61;
    fo.rows = 51;
    const Rig rig = builtinFace(fo);
    TrajectoryOptions to;
    to.frames = 6;
    writeTumSequence((root / "tum").string(), rig, makeTrajectory(rig, to));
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
