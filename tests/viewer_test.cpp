// glTF with wrinkle maps as textures (Khronos validator) and the animation viewer in
// headless Chromium (issue 22). Skips with a reason when node, the npm packages or
// chromium are absent (scripts/setup-deps.sh installs chromium and nodejs; the build
// installs three and gltf-validator from npm, cmake/WrinkleWebPackages.cmake).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_support.hpp"
#include "web_support.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/viewer_html.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/wrinklemap/wrinkle_map.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

/// The built-in face (coarse grid) and a browRaiser wrinkle map with horizontal
/// forehead furrows (u = azimuth 0..1, v = elevation 0..1: forehead at v 0.74-0.9).
struct ViewerCase {
    Rig rig;
    std::vector<WrinkleMap> maps;
    RigAnimation anim;
};

ViewerCase viewerCase() {
    ViewerCase c;
    FaceLabOptions fo;
    fo.columns = 121;
    fo.rows = 101;
    c.rig = builtinFace(fo);
    const int side = 512;
    WrinkleMap m;
    m.name = "browRaiser";
    m.displacementMm = cv::Mat::zeros(side, side, CV_32F);
    m.mask = cv::Mat::zeros(side, side, CV_8U);
    const int x0 = int(0.38 * side), x1 = int(0.62 * side), y0 = int((1 - 0.90) * side), y1 = int((1 - 0.74) * side);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) m.displacementMm.at<float>(y, x) = float(-0.4 * std::pow(std::sin(M_PI * (y - y0) / 9.0), 8));
    cv::rectangle(m.mask, cv::Rect(x0, y0, x1 - x0, y1 - y0), cv::Scalar(255), cv::FILLED);
    m.mmPerTexel = measureMapPitch(c.rig.neutral, side).medianMm;
    c.maps.push_back(m);
    // Three frames: neutral, peak browRaiser, neutral; the head still.
    const int k = c.rig.find("browRaiser");
    for (int f = 0; f < 3; ++f) {
        Eigen::VectorXd w = Eigen::VectorXd::Zero(c.rig.numShapes());
        if (f == 1) w[k] = 1.0;
        c.anim.times.push_back(f / 30.0);
        c.anim.weights.push_back(w);
        Pose p = Pose::Identity();
        p.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();  // rig y up, z out -> camera y down, z ahead
        p.translation() = Eigen::Vector3d(0, 0, 0.6);
        c.anim.headPoses.push_back(p);
    }
    return c;
}

}  // namespace

TEST(GltfWrinkleMaps, TexturesDecodeToTheMapsAndTheKhronosValidatorFindsNoErrors) {
    const ViewerCase c = viewerCase();
    const fs::path dir = test::tempDir("gltf_wrinkle_maps");
    const std::string file = (dir / "animation.gltf").string();
    GltfExportOptions o;
    o.wrinkleMaps = &c.maps;
    const GltfExportResult r = exportGltf(file, c.rig, o, &c.anim);
    EXPECT_EQ(r.wrinkleMaps, 1);
    // The extras describe the map, the displacement texture decodes back to it.
    std::ifstream in(file);
    const nlohmann::json g = nlohmann::json::parse(in);
    const auto& wm = g["meshes"][0]["extras"]["wrinkleMaps"];
    ASSERT_EQ(wm["format"], "libwrinkle-wrinkle-maps");
    ASSERT_EQ(wm["maps"].size(), 1u);
    const auto& e = wm["maps"][0];
    EXPECT_EQ(e["target"], c.rig.find("browRaiser"));
    ASSERT_EQ(g["textures"].size(), 2u);
    EXPECT_EQ(g["images"][0]["mimeType"], "image/png");
    const Rig back = importGltfRig(file);  // the geometry reader skips the textures
    EXPECT_EQ(back.numShapes(), c.rig.numShapes());

    const std::string node = test::findProgram({"node", "nodejs"});
    if (node.empty()) GTEST_SKIP() << "node not found (scripts/setup-deps.sh installs nodejs): validator not run";
    if (!fs::exists(test::npmModules() + "/gltf-validator/package.json"))
        GTEST_SKIP() << "npm package gltf-validator not in " << test::npmModules() << " (configure with npm online)";
    std::string out;
    const int rc = test::runShell("NODE_PATH='" + test::npmModules() + "' '" + node + "' '" + WRINKLE_SOURCE_DIR +
                                      "/tests/web/validate_gltf.js' '" + file + "'",
                                  &out);
    std::printf("  gltf-validator: %s\n", out.c_str());
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("\"numErrors\":0"), std::string::npos) << out;
    // Also the plain export (no maps, no animation): what build-rig writes as rig.gltf.
    exportGltf((dir / "rig.gltf").string(), c.rig);
    EXPECT_EQ(test::runShell("NODE_PATH='" + test::npmModules() + "' '" + node + "' '" + WRINKLE_SOURCE_DIR +
                                 "/tests/web/validate_gltf.js' '" + (dir / "rig.gltf").string() + "'",
                             &out),
              0)
        << out;
    fs::remove_all(dir);
}

TEST(Viewer, BrowRaiserFrameShowsForeheadWrinklesOnlyWithWrinklesOn) {
    const std::string chromium = test::findProgram({"chromium", "chromium-browser", "google-chrome"});
    if (chromium.empty()) GTEST_SKIP() << "chromium not found (scripts/setup-deps.sh installs it): viewer not tested";
    if (findThreeJs().empty()) GTEST_SKIP() << "three.js not found (configure with npm online, or set WRINKLE_THREEJS)";
    const ViewerCase c = viewerCase();
    const fs::path dir = test::tempDir("viewer");
    const std::string gltf = (dir / "animation.gltf").string(), html = (dir / "viewer.html").string();
    GltfExportOptions o;
    o.wrinkleMaps = &c.maps;
    exportGltf(gltf, c.rig, o, &c.anim);
    writeViewerHtml(html, gltf);
    const int W = 480, H = 360;
    auto shot = [&](const std::string& query, const std::string& name) {
        const std::string png = (dir / (name + ".png")).string();
        std::string out;
        const int rc = test::runShell("timeout 120 " + test::chromiumCommand(chromium, W, H) + " --screenshot='" + png +
                                          "' 'file://" + html + "?size=" + std::to_string(W) + "x" + std::to_string(H) +
                                          "&pose=0&" + query + "'",
                                      &out);
        cv::Mat img = cv::imread(png, cv::IMREAD_GRAYSCALE);
        EXPECT_EQ(rc, 0) << out;
        EXPECT_FALSE(img.empty()) << "no screenshot " << png << ": " << out;
        if (!img.empty() && img.size() != cv::Size(W, H)) cv::resize(img, img, cv::Size(W, H));
        return img;
    };
    const cv::Mat mask = shot("show=mask:browRaiser", "mask"), neutral = shot("frame=0", "neutral"),
                  neutralOff = shot("frame=0&wrinkles=0", "neutral_off"), on = shot("frame=1&wrinkles=1", "peak_on"),
                  off = shot("frame=1&wrinkles=0", "peak_off");
    ASSERT_FALSE(mask.empty() || neutral.empty() || neutralOff.empty() || on.empty() || off.empty());
    const cv::Mat forehead = mask > 128, face = neutral != neutral.at<uchar>(0, 0);
    const cv::Mat elsewhere = face & ~forehead;
    const int area = cv::countNonZero(forehead);
    ASSERT_GT(area, 500) << "the forehead region is not on screen (mask.png in " << dir << ")";
    ASSERT_GT(cv::countNonZero(elsewhere), 10 * area) << "the face is not on screen (neutral.png in " << dir << ")";
    auto meanDiff = [&](const cv::Mat& a, const cv::Mat& b, const cv::Mat& where) {
        cv::Mat d;
        cv::absdiff(a, b, d);
        return cv::mean(d, where)[0];
    };
    // Furrows: fine-scale contrast (difference from a copy blurred at 2 px) in the forehead;
    // the brow raise's own smooth shading change is coarser than that.
    auto furrows = [&](const cv::Mat& a) {
        cv::Mat f, b, d;
        a.convertTo(f, CV_32F);
        cv::GaussianBlur(f, b, cv::Size(0, 0), 2);
        cv::absdiff(f, b, d);
        return cv::mean(d, forehead)[0];
    };
    const double fN = furrows(neutral), fOn = furrows(on), fOff = furrows(off);
    const double wrinkleForehead = meanDiff(on, off, forehead), wrinkleElsewhere = meanDiff(on, off, elsewhere);
    std::printf("  forehead %d px: furrow contrast neutral %.2f, peak browRaiser with wrinkles %.2f, without %.2f; "
                "|peak on - peak off| %.2f grey levels in the forehead, %.3f elsewhere on the face; neutral on vs off "
                "%.3f; |peak on - neutral| %.2f, |peak off - neutral| %.2f (screenshots in %s)\n",
                area, fN, fOn, fOff, wrinkleForehead, wrinkleElsewhere, meanDiff(neutral, neutralOff, face),
                meanDiff(on, neutral, forehead), meanDiff(off, neutral, forehead), dir.c_str());
    EXPECT_GT(fOn, 2.0 * fN);                          // wrinkles on: forehead lines at the brow raise
    EXPECT_GT(fOn, 2.0 * fOff);
    EXPECT_LT(std::abs(fOff - fN), 0.25 * (fOn - fN));  // wrinkles off: no more lines than the neutral frame
    EXPECT_GT(wrinkleForehead, 3.0);
    EXPECT_LT(wrinkleElsewhere, 0.1 * wrinkleForehead); // the map's region mask keeps them on the forehead
    EXPECT_LT(meanDiff(neutral, neutralOff, face), 0.2);  // weight 0: the maps add nothing
    if (!std::getenv("WRINKLE_KEEP_TEST_OUTPUT")) fs::remove_all(dir);
}

TEST(Viewer, BadInputGivesClearErrors) {
    const fs::path dir = test::tempDir("viewer_bad");
    const std::string html = (dir / "viewer.html").string();
    { std::ofstream(dir / "three.min.js") << "var THREE = {};"; }
    ViewerOptions o;
    o.threeJs = (dir / "three.min.js").string();
    auto message = [&](const std::string& gltf, const ViewerOptions& opt) {
        try {
            writeViewerHtml(html, gltf, opt);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    std::string e = message((dir / "missing.gltf").string(), o);  // missing file
    EXPECT_NE(e.find("missing.gltf"), std::string::npos) << e;
    { std::ofstream(dir / "cut.gltf") << "{\"asset\": {\"version\": \"2.0\"}, \"buffers\": [{\"uri\": \"data:appl"; }  // truncated
    e = message((dir / "cut.gltf").string(), o);
    EXPECT_NE(e.find("cut.gltf"), std::string::npos) << e;
    EXPECT_THROW(writeViewerHtml(html, (dir / "cut.gltf").string(), o), InvalidInputError);
    { std::ofstream(dir / "external.gltf") << "{\"asset\": {\"version\": \"2.0\"}, \"buffers\": [{\"uri\": \"a.bin\"}]}"; }
    e = message((dir / "external.gltf").string(), o);
    EXPECT_NE(e.find("embedded"), std::string::npos) << e;
    ViewerOptions noThree;
    noThree.threeJs = (dir / "nothere.js").string();
    e = message((dir / "external.gltf").string(), noThree);
    EXPECT_NE(e.find("nothere.js"), std::string::npos) << e;
    EXPECT_FALSE(fs::exists(html));  // nothing half-written
    fs::remove_all(dir);
}
