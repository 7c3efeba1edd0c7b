// Integration tests of `wrinkle-synth run` on files: a face-lab photo with known
// wrinkles, bad inputs (clear errors, no output files left), and batch mode.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <opencv2/imgproc.hpp>
#include <sys/wait.h>

#include "cli_support.hpp"
#include "displace_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

struct Files {
    fs::path dir;
    std::string photo, mesh, meshPly, camera, wrongCamera, landmarks, exemplars;
};

const Files& files() {
    static Files f = [] {
        Files f;
        f.dir = test::tempDir("wrinkle_synth_cli");
        const test::FaceLabCase c = test::makeFaceLabCase();
        f.photo = (f.dir / "photo.png").string();
        writeImage(f.photo, c.input.image);
        f.mesh = (f.dir / "face.obj").string();
        writeMesh(f.mesh, c.input.mesh);
        f.meshPly = (f.dir / "face.ply").string();
        writeMesh(f.meshPly, c.input.mesh);
        f.camera = (f.dir / "camera.json").string();
        writeJson(f.camera, toJson(c.input.mapping.camera));
        Camera wrong = c.input.mapping.camera;
        wrong.intrinsics.width = 640;
        wrong.intrinsics.height = 480;
        f.wrongCamera = (f.dir / "camera_640x480.json").string();
        writeJson(f.wrongCamera, toJson(wrong));
        f.landmarks = (f.dir / "landmark_vertices.json").string();
        writeJson(f.landmarks, nlohmann::json(c.input.landmarkVertices));
        f.exemplars = (f.dir / "exemplars").string();
        c.input.exemplars.save(f.exemplars);
        return f;
    }();
    return f;
}

struct ToolRun {
    int code = -1;
    std::string out, err;
};

std::string slurp(const fs::path& p) {
    std::ifstream is(p);
    std::stringstream s;
    s << is.rdbuf();
    return s.str();
}

// `wrinkle-synth <subcommand> <args>`.
ToolRun tool(const std::string& subcommand, const std::string& args, const std::string& stdinFile = "") {
    const fs::path d = files().dir;
    const std::string cmd = test::toolPath("wrinkle-synth") + " " + subcommand + " " + args + " > " + (d / "stdout.txt").string() + " 2> " +
                            (d / "stderr.txt").string() + (stdinFile.empty() ? "" : " < " + stdinFile);
    ToolRun r;
    const int s = std::system(cmd.c_str());
    r.code = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    r.out = slurp(d / "stdout.txt");
    r.err = slurp(d / "stderr.txt");
    return r;
}

ToolRun run(const std::string& args, const std::string& stdinFile = "") { return tool("run", args, stdinFile); }

std::string common(const std::string& out) {
    const Files& f = files();
    return "--image " + f.photo + " --mesh " + f.mesh + " --exemplars " + f.exemplars + " --landmark-vertices " + f.landmarks +
           " --out " + out;
}

bool emptyOrAbsent(const fs::path& p) { return !fs::exists(p) || fs::is_empty(p); }

}  // namespace

TEST(WrinkleSynthCli, RunsTheWholeStageAndWritesEveryOutput) {
    const fs::path out = files().dir / "out_ok";
    const ToolRun r = run(common(out.string()) + " --camera " + files().camera + " --preview");
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("displace:"), std::string::npos) << r.out;
    for (const char* n : {"wrinkled.obj", "height.exr", "regions.json", "overlay.png", "preview.png", "report.json"})
        EXPECT_TRUE(fs::is_regular_file(out / n)) << n;
    const FaceMesh in = readMesh(files().mesh), m = readMesh((out / "wrinkled.obj").string());
    EXPECT_GT(m.numVertices(), in.numVertices());
    EXPECT_TRUE(m.hasUvs());
    // original vertices first, in order: most are untouched (OBJ keeps 6 digits), the rest moved by < 2 mm
    const Eigen::VectorXd moved = (m.vertices.topRows(in.numVertices()) - in.vertices).rowwise().norm();
    EXPECT_GT((moved.array() < 1e-3).count(), in.numVertices() / 2);
    EXPECT_LT(moved.maxCoeff(), 2.0);
    const ExrImage h = readExr((out / "height.exr").string(), {"h", "mask"});
    double lo, hi;
    cv::minMaxLoc(h.channel("h"), &lo, &hi);
    EXPECT_LT(lo, -0.05);
    // The wrinkles in the mesh's UV space (issue 22): displacement + mask, 16-bit normals.
    const ExrImage map = readExr((out / "wrinkle_map.exr").string(), {"h", "mask"});
    cv::minMaxLoc(map.channel("h"), &lo, &hi);
    EXPECT_LT(lo, -0.05);
    EXPECT_GE(map.width(), 256);
    const cv::Mat normals = readImageUnchanged((out / "wrinkle_map_normal.png").string());
    EXPECT_EQ(normals.depth(), CV_16U);
    EXPECT_EQ(normals.size(), map.channel("h").size());
    const nlohmann::json rep = readJson((out / "report.json").string());
    EXPECT_GT(rep["displace"]["added_vertices"].get<int>(), 0);
    EXPECT_LE(rep["displace"]["max_outside_mm"].get<double>(), 0.1);
    EXPECT_TRUE(emptyOrAbsent(out / ".staging"));
    for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().filename().string().rfind(".staging", 0), std::string::npos);
    // preview: two 560-px rows of views, the camera row, then the close-up (2 x 2 tiles of
    // half the width); under its raking light the wrinkled mesh differs from the smooth one
    const cv::Mat pv = readColorImage((out / "preview.png").string());
    ASSERT_GE(pv.rows, 2 * 560 + pv.cols) << pv.cols << "x" << pv.rows;
    const int t = pv.cols / 2;
    cv::Mat before, after, diff;
    cv::cvtColor(pv(cv::Rect(0, pv.rows - t, t, t)), before, cv::COLOR_BGR2GRAY);
    cv::cvtColor(pv(cv::Rect(t, pv.rows - t, t, t)), after, cv::COLOR_BGR2GRAY);
    cv::absdiff(before(cv::Rect(0, 30, t, t - 30)), after(cv::Rect(0, 30, t, t - 30)), diff);  // below the labels
    EXPECT_GT(cv::mean(diff)[0], 0.3) << "close-up before and after look the same";
    EXPECT_GT(cv::countNonZero(diff > 8), t * t / 200) << "no visible furrow in the close-up";
    // below the modelling views, the face and close-up tiles take their window's shape: no
    // padding (its colour 36,30,28) beside a window taller than wide
    const cv::Mat lower = pv(cv::Rect(0, 2 * 560, pv.cols, pv.rows - 2 * 560));
    cv::Mat padColour;
    cv::inRange(lower, cv::Scalar(36, 30, 28), cv::Scalar(36, 30, 28), padColour);
    EXPECT_LT(cv::countNonZero(padColour), int(lower.total() / 100)) << "padded preview tiles";
}

TEST(WrinkleSynthCli, MismatchedImageAndCameraIsAClearErrorWithNoOutputs) {
    const fs::path out = files().dir / "out_mismatch";
    const ToolRun r = run(common(out.string()) + " --camera " + files().wrongCamera);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("480x600 but camera"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(out));
}

TEST(WrinkleSynthCli, DetectWithMeshLandmarksWritesRegionsMaskAndOverlay) {
    // The capture path: landmarks are the fitted mesh's landmark vertices seen by its camera (no dlib).
    const Files& f = files();
    const fs::path out = f.dir / "detect_ok";
    const ToolRun r = tool("detect", "--image " + f.photo + " --mesh " + f.mesh + " --camera " + f.camera +
                                         " --landmark-vertices " + f.landmarks + " --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("mesh: 68 landmarks"), std::string::npos) << r.out;
    for (const char* n : {"regions.json", "wrinkle_mask.png", "overlay.png", "landmarks.json"})
        EXPECT_TRUE(fs::is_regular_file(out / n)) << n;
    const nlohmann::json j = readJson((out / "regions.json").string());
    EXPECT_GT(j["regions"].size(), 0u) << j.dump();
    EXPECT_EQ(j["landmarks"]["source"], "mesh");
    EXPECT_GT(j["local_epsilon_window"].get<double>(), 0.0);
    EXPECT_GT(j["chain_gap"].get<double>(), 0.0);
    const cv::Mat photo = readColorImage(f.photo), overlay = readColorImage((out / "overlay.png").string());
    const cv::Mat mask = readGrayImage((out / "wrinkle_mask.png").string());
    EXPECT_EQ(overlay.size(), photo.size());
    EXPECT_EQ(mask.size(), photo.size());
    EXPECT_GT(cv::countNonZero(mask), 0);
}

TEST(WrinkleSynthCli, DetectBadMeshInputsAreClearErrorsWithNoOutputs) {
    const Files& f = files();
    const fs::path bad = f.dir / "lmv_short.json";
    writeJson(bad.string(), nlohmann::json({1, 2, 3}));
    struct Row {
        std::string args, file, needle;
    };
    const std::string base = "--image " + f.photo + " --mesh " + f.mesh;
    for (const Row& row : std::vector<Row>{
             {base + " --camera " + f.wrongCamera + " --landmark-vertices " + f.landmarks, f.photo, "but camera"},
             {base + " --camera " + f.camera + " --landmark-vertices " + bad.string(), bad.string(), "expected 68 landmark vertices"},
             {base + " --camera " + (f.dir / "missing_camera.json").string() + " --landmark-vertices " + f.landmarks,
              (f.dir / "missing_camera.json").string(), "missing_camera.json"},
             {base + " --landmark-vertices " + f.landmarks, "", "--mesh and --camera go together"},
             {base + " --camera " + f.camera, "", "--mesh needs --landmark-vertices"}}) {
        const fs::path out = f.dir / "detect_bad";
        fs::remove_all(out);
        const ToolRun r = tool("detect", row.args + " --out " + out.string());
        EXPECT_NE(r.code, 0) << row.args;
        EXPECT_NE(r.err.find(row.needle), std::string::npos) << row.args << ": " << r.err;
        if (!row.file.empty()) {
            EXPECT_NE(r.err.find(fs::path(row.file).filename().string()), std::string::npos) << r.err;
        }
        EXPECT_TRUE(emptyOrAbsent(out)) << row.args;
    }
}

TEST(WrinkleSynthCli, UvModeNeedsAMeshWithUvs) {
    const fs::path out = files().dir / "out_nouv";
    const Files& f = files();
    const ToolRun r = run("--image " + f.photo + " --mesh " + f.meshPly + " --uv --exemplars " + f.exemplars + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("no UVs"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("face.ply"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(out));
}

TEST(WrinkleSynthCli, EmptyExemplarFolderAndCorruptExrAreClearErrors) {
    const Files& f = files();
    const fs::path empty = f.dir / "empty_exemplars";
    fs::create_directories(empty);
    const fs::path out1 = f.dir / "out_empty";
    ToolRun r = run("--image " + f.photo + " --mesh " + f.mesh + " --camera " + f.camera + " --exemplars " + empty.string() +
                " --out " + out1.string());
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find("empty_exemplars"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(out1));

    const fs::path bad = f.dir / "corrupt_exemplars";
    fs::remove_all(bad);
    fs::copy(f.exemplars, bad);
    std::string exr;
    for (const auto& e : fs::directory_iterator(bad))
        if (e.path().extension() == ".exr") exr = e.path().string();
    ASSERT_FALSE(exr.empty());
    { std::ofstream os(exr, std::ios::binary | std::ios::trunc); os << "v/1\x01 this is not an EXR file"; }
    const fs::path out2 = f.dir / "out_corrupt";
    r = run("--image " + f.photo + " --mesh " + f.mesh + " --camera " + f.camera + " --exemplars " + bad.string() + " --out " +
            out2.string());
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_NE(r.err.find(fs::path(exr).filename().string()), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(out2));
}

TEST(WrinkleSynthCli, BatchKeepsGoingPastAFailedJobAndExitsNonZero) {
    const Files& f = files();
    const fs::path okOut = f.dir / "batch_ok", badOut = f.dir / "batch_bad";
    const fs::path jobs = f.dir / "jobs.txt";
    {
        std::ofstream os(jobs);
        os << "# one bad, one good\n";
        os << "--image " << f.photo << " --mesh " << f.mesh << " --camera " << f.wrongCamera << " --out " << badOut.string() << "\n\n";
        os << "--image " << f.photo << " --mesh " << f.mesh << " --camera " << f.camera << " --out " << okOut.string() << "\n";
    }
    // flags given on the command line are every job's defaults
    const ToolRun r = run("--exemplars " + f.exemplars + " --landmark-vertices " + f.landmarks + " --jobs -", jobs.string());
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("batch: 2 job(s), 1 succeeded, 0 skipped (already complete), 1 failed"), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("job 1"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(badOut));
    EXPECT_TRUE(fs::is_regular_file(okOut / "wrinkled.obj"));
    EXPECT_TRUE(fs::is_regular_file(okOut / "height.exr"));
}

namespace {

bool hasStaging(const fs::path& dir) {
    for (const auto& n : test::entriesOf(dir))
        if (n.rfind(".staging", 0) == 0 || n.find(".tmp") != std::string::npos) return true;
    return false;
}

std::vector<std::string> batchArgs(const fs::path& jobs) {
    const Files& f = files();
    return {test::toolPath("wrinkle-synth"), "run", "--exemplars", f.exemplars, "--landmark-vertices", f.landmarks,
            "--camera", f.camera, "--em-iterations", "1", "--no-refine", "--jobs", jobs.string()};  // quick jobs
}

}  // namespace

TEST(WrinkleSynthCli, InterruptedBatchKeepsFinishedJobsAndAResumeSkipsThem) {
    const Files& f = files();
    const fs::path root = f.dir / "interrupt";
    fs::remove_all(root);
    fs::create_directories(root);
    const int n = 3;
    const fs::path jobs = root / "jobs.txt";
    {
        std::ofstream os(jobs);
        for (int i = 1; i <= n; ++i)
            os << "--image " << f.photo << " --mesh " << f.mesh << " --out " << (root / ("out" + std::to_string(i))).string()
               << "\n";
    }
    // SIGTERM as soon as job 2 starts: job 1 is complete, job 2 is stopped part way.
    test::Child c(batchArgs(jobs), root, "first");
    ASSERT_TRUE(c.started());
    ASSERT_TRUE(c.waitForOutput("== job 2", 300)) << c.stdoutSoFar();
    c.signal(SIGTERM);
    const test::ChildResult r1 = c.wait();
    EXPECT_EQ(r1.code, 130) << r1.out << r1.err;
    EXPECT_NE(r1.out.find("(interrupted"), std::string::npos) << r1.out;
    EXPECT_TRUE(wrinkleSynthOutputsComplete((root / "out1").string(), f.photo));
    const std::string report1 = test::readText(root / "out1" / "report.json");
    int complete = 0;
    for (int i = 1; i <= n; ++i) {
        const fs::path o = root / ("out" + std::to_string(i));
        EXPECT_FALSE(hasStaging(o)) << o;
        if (wrinkleSynthOutputsComplete(o.string(), f.photo)) ++complete;
        else EXPECT_TRUE(emptyOrAbsent(o)) << o << ": a stopped job left files";
    }
    EXPECT_FALSE(fs::exists(root / "out3")) << "a job started after the signal";
    // job 2 normally stops within one synthesis step; if it was already saving it finishes
    EXPECT_GE(complete, 1);
    EXPECT_LE(complete, 2);
    std::printf("first run: exit %d, %d of %d complete\n%s%s", r1.code, complete, n, r1.out.c_str(), r1.err.c_str());

    // the rerun resumes: finished jobs are skipped (report.json untouched), the rest are done
    const test::ChildResult r2 = test::runChild(batchArgs(jobs), root, "second");
    EXPECT_EQ(r2.code, 0) << r2.out << r2.err;
    const std::string summary = "batch: " + std::to_string(n) + " job(s), " + std::to_string(n - complete) + " succeeded, " +
                                std::to_string(complete) + " skipped (already complete), 0 failed";
    EXPECT_NE(r2.out.find(summary), std::string::npos) << r2.out;
    EXPECT_NE(r2.out.find("== job 1 (line 1): " + f.photo + ": skipped"), std::string::npos) << r2.out;
    for (int i = 1; i <= n; ++i) {
        const fs::path o = root / ("out" + std::to_string(i));
        EXPECT_TRUE(wrinkleSynthOutputsComplete(o.string(), f.photo)) << o;
        EXPECT_TRUE(fs::is_regular_file(o / "wrinkled.obj")) << o;
        EXPECT_FALSE(hasStaging(o)) << o;
    }
    EXPECT_EQ(test::readText(root / "out1" / "report.json"), report1);
    std::printf("second run: exit %d\n%s", r2.code, r2.out.c_str());

    // --no-resume redoes a finished job
    {
        std::ofstream os(jobs);
        os << "--image " << f.photo << " --mesh " << f.mesh << " --out " << (root / "out1").string() << "\n";
    }
    std::vector<std::string> args = batchArgs(jobs);
    args.push_back("--no-resume");
    const test::ChildResult r3 = test::runChild(args, root, "third");
    EXPECT_EQ(r3.code, 0) << r3.out << r3.err;
    EXPECT_NE(r3.out.find("batch: 1 job(s), 1 succeeded, 0 skipped"), std::string::npos) << r3.out;
    EXPECT_NE(test::readText(root / "out1" / "report.json"), report1);
}

TEST(WrinkleSynthCli, UnwritableOrFullOutputFailsThatJobAndKeepsEarlierResults) {
    const Files& f = files();
    const fs::path root = f.dir / "diskfull";
    fs::remove_all(root);
    fs::create_directories(root);
    test::TinyFs tiny(root / "tiny", "64k");  // smaller than one job's outputs (the mesh alone is ~0.5 MB)
    { std::ofstream os(root / "afile"); os << "a file, not a folder\n"; }
    const fs::path good = root / "good", full = tiny.dir() / "out", underFile = root / "afile" / "out";
    const std::string proc = "/proc/wrinkle_test_out";
    const fs::path jobs = root / "jobs.txt";
    {
        std::ofstream os(jobs);
        os << "--image " << f.photo << " --mesh " << f.mesh << " --out " << good.string() << "\n";
        if (tiny.mounted()) os << "--image " << f.photo << " --mesh " << f.mesh << " --out " << full.string() << "\n";
        os << "--image " << f.photo << " --mesh " << f.mesh << " --out " << underFile.string() << "\n";
        os << "--image " << f.photo << " --mesh " << f.mesh << " --out " << proc << "\n";
    }
    const test::ChildResult r = test::runChild(batchArgs(jobs), root, "batch");
    std::printf("%s%s", r.out.c_str(), r.err.c_str());
    const int failed = tiny.mounted() ? 3 : 2;
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("batch: " + std::to_string(failed + 1) + " job(s), 1 succeeded, 0 skipped (already complete), " +
                         std::to_string(failed) + " failed"),
              std::string::npos)
        << r.out;
    EXPECT_TRUE(wrinkleSynthOutputsComplete(good.string(), f.photo));  // the earlier job's results are intact
    EXPECT_NO_THROW(readMesh((good / "wrinkled.obj").string()));
    EXPECT_NE(r.err.find(underFile.string() + ": cannot create the output folder"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(proc), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(proc));
    if (tiny.mounted()) {
        EXPECT_NE(r.err.find(full.string() + "/wrinkled.obj: write failed: No space left on device"), std::string::npos)
            << r.err;
        EXPECT_TRUE(test::entriesOf(tiny.dir()).empty()) << "left behind on the full disk: " << test::entriesOf(tiny.dir()).size();
    }
    // every failure is an I/O error: exit 3 per job
    size_t threes = 0;
    for (size_t at = r.out.find("exit 3"); at != std::string::npos; at = r.out.find("exit 3", at + 1)) ++threes;
    EXPECT_EQ(threes, size_t(failed)) << r.out;
    if (!tiny.mounted()) GTEST_SKIP() << tiny.skipReason() << " (the other unwritable outputs were checked)";
}

// A plain photo without a capture camera: --mesh procedural --camera fit fits a camera to
// the photo's 68 landmarks (here given as JSON: the true mesh's landmarks seen by the
// true camera) through the procedural face's landmark vertices, and runs the whole stage.
TEST(WrinkleSynthCli, CameraFitOnTheBuiltinFace) {
    const Files& f = files();
    const Camera truth = cameraFromJson(readJson(f.camera), f.camera);
    const FaceMesh mesh = readMesh(f.mesh);
    const FaceLandmarks lm = projectMeshLandmarks(mesh.vertices * 0.001, readJson(f.landmarks).get<std::vector<int>>(), truth);
    ASSERT_TRUE(lm.found());
    const std::string lmFile = (f.dir / "photo_landmarks.json").string();
    writeJson(lmFile, toJson(lm));
    const fs::path out = f.dir / "out_fit";
    const ToolRun r = run("--image " + f.photo + " --mesh procedural --camera fit --focal 1150 --landmarks " + lmFile +
                          " --exemplars " + f.exemplars + " --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("camera fit: 68 landmarks"), std::string::npos) << r.out;
    const nlohmann::json rep = readJson((out / "report.json").string());
    const Camera fitted = cameraFromJson(rep["camera"], "report.json camera");
    // same face shape on a finer grid: the fitted camera is close to the true one
    EXPECT_LT((fitted.worldToCamera.translation() - truth.worldToCamera.translation()).norm(), 0.02);
    EXPECT_GT(rep["displace"]["displaced_vertices"].get<int>(), 100);
    EXPECT_LE(rep["displace"]["max_outside_mm"].get<double>(), 0.1);
    EXPECT_TRUE(fs::is_regular_file(out / "wrinkled.obj"));
}

TEST(WrinkleSynthCli, CameraFitNeedsLandmarkVertices) {
    const Files& f = files();
    const fs::path out = f.dir / "out_fit_novertices";
    const ToolRun r = run("--image " + f.photo + " --mesh " + f.mesh + " --camera fit --exemplars " + f.exemplars +
                          " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--camera fit needs the mesh's 68 landmark vertices"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(out));
}

TEST(WrinkleSynthCli, KnownLightDirectionMustBeNonZero) {
    const Files& f = files();
    const fs::path out = f.dir / "out_zero_light";
    const ToolRun r = run(common(out.string()) + " --camera " + f.camera + " --light-direction 0,0,0");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--light-direction must be a non-zero X,Y,Z"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(out));
}

// --edge-smooth reaches the detector (fewer edge points on a smoother luminance);
// --photo-smooth out of range is a one-line error with nothing written.
TEST(WrinkleSynthCli, EdgeAndPhotoSmoothingFlags) {
    const Files& f = files();
    auto edgePoints = [](const std::string& out) {
        const size_t at = out.find(" edge points");
        if (at == std::string::npos) return -1L;
        size_t from = out.rfind(' ', at - 1);
        return std::stol(out.substr(from + 1, at - from - 1));
    };
    const ToolRun plain = run(common((f.dir / "out_edge1").string()) + " --camera " + f.camera);
    const ToolRun smooth =
        run(common((f.dir / "out_edge3").string()) + " --camera " + f.camera + " --edge-smooth 3 --photo-smooth 0.5");
    ASSERT_EQ(plain.code, 0) << plain.err;
    ASSERT_EQ(smooth.code, 0) << smooth.err;
    const long a = edgePoints(plain.out), b = edgePoints(smooth.out);
    ASSERT_GT(a, 0) << plain.out;
    EXPECT_GE(b, 0) << smooth.out;
    EXPECT_LT(b, a / 2) << "default " << a << ", --edge-smooth 3: " << b;
    const fs::path out = f.dir / "out_bad_photo_smooth";
    const ToolRun bad = run(common(out.string()) + " --camera " + f.camera + " --photo-smooth -1");
    EXPECT_EQ(bad.code, 2) << bad.err;
    EXPECT_NE(bad.err.find("photo smoothing must be in [0, 20] mm"), std::string::npos) << bad.err;
    EXPECT_TRUE(emptyOrAbsent(out));
}

// Real data: the Biden portrait through the CLI with no camera (dlib landmarks, fitted
// camera, built-in face) and the Lee Perry-Smith exemplar set made by wrinkle-extract
// (the demo's command line). It runs, finds a region on the forehead and displaces it.
TEST(RealData, BidenThroughTheCliWithAFittedCamera) {
    WRINKLE_REQUIRE_DATA("leeperrysmith");
    if (!fs::is_regular_file(data + "/photos/biden.jpg")) GTEST_SKIP() << "photos/biden.jpg missing";
    if (!fs::is_regular_file(defaultLandmarkModelPath())) GTEST_SKIP() << "dlib landmark model missing";
    const fs::path dir = test::tempDir("wrinkle_synth_cli_biden");
    const std::string lps = data + "/leeperrysmith/";
    const std::string extract = test::toolPath("wrinkle-extract") + " --mesh " + lps + "LeePerrySmith.obj --texture " + lps +
                                "Map-COL.jpg --displacement " + lps +
                                "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg --mm-per-unit 900 --disp-scale 4 "
                                "--resolution 2048 --crop-uv forehead=0.40,0.77,0.60,0.88 --out " +
                                (dir / "exemplars").string() + " > " + (dir / "extract.txt").string() + " 2>&1";
    ASSERT_EQ(std::system(extract.c_str()), 0) << slurp(dir / "extract.txt");
    const fs::path out = dir / "out";
    const ToolRun r = run("--image " + data + "/photos/biden.jpg --mesh procedural --camera fit --exemplars " +
                          (dir / "exemplars").string() + " --out " + out.string() + " --preview");
    std::printf("%s", r.out.c_str());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    for (const char* n : {"wrinkled.obj", "height.exr", "regions.json", "overlay.png", "preview.png", "report.json"})
        EXPECT_TRUE(fs::is_regular_file(out / n)) << n;
    const nlohmann::json reg = readJson((out / "regions.json").string());
    double browY = 1e9;
    for (int i = 17; i <= 26; ++i) browY = std::min(browY, reg["landmarks"]["points"][i][1].get<double>());
    int forehead = 0;
    for (const auto& g : reg["regions"]) forehead += g["y"].get<double>() + 0.5 * g["height"].get<double>() < browY;
    EXPECT_GE(forehead, 1) << "no region above the brows";
    const nlohmann::json rep = readJson((out / "report.json").string());
    EXPECT_GT(rep["displace"]["displaced_vertices"].get<int>(), 100);
    EXPECT_LE(rep["displace"]["max_outside_mm"].get<double>(), 0.1);
    std::printf("outputs in %s\n", out.string().c_str());
    // "Lines where the photo has them": above the brows, the synthesized height re-shaded
    // under the estimated light should look like the photo's band-passed luminance (blur
    // 0.5 mm minus blur 3 mm of skin): shading varies as -(dh/dx lx + dh/dy ly) for a light
    // (lx, ly, lz) in the camera frame (x right, y down, as the image).
    const cv::Mat photoLum = [&] {
        cv::Mat g, f;
        cv::cvtColor(readColorImage(data + "/photos/biden.jpg"), g, cv::COLOR_BGR2GRAY);
        g.convertTo(f, CV_32F, 1.0 / 255.0);
        return f;
    }();
    auto reshadedCorrelation = [&](const fs::path& folder) {
        const ExrImage h = readExr((folder / "height.exr").string(), {"h", "mask"});
        const cv::Mat hm = h.channel("h");
        const nlohmann::json report = readJson((folder / "report.json").string());
        const double pitch = report["mm_per_pixel"].get<double>();
        cv::Mat fine, coarse;
        cv::GaussianBlur(photoLum, fine, cv::Size(), 0.5 / pitch);
        cv::GaussianBlur(photoLum, coarse, cv::Size(), 3.0 / pitch);
        const cv::Mat band = fine - coarse;
        const double lx = report["light"]["direction"][0].get<double>(), ly = report["light"]["direction"][1].get<double>();
        double sh = 0, sb = 0, shh = 0, sbb = 0, shb = 0;
        long n = 0;
        for (int y = 1; y + 1 < hm.rows && y < browY; ++y)
            for (int x = 1; x + 1 < hm.cols; ++x) {
                if (hm.at<float>(y, x) == 0) continue;
                const double hx = 0.5 * (hm.at<float>(y, x + 1) - hm.at<float>(y, x - 1));
                const double hy = 0.5 * (hm.at<float>(y + 1, x) - hm.at<float>(y - 1, x));
                const double a = -(hx * lx + hy * ly);
                const double b = band.at<float>(y, x);
                sh += a, sb += b, shh += a * a, sbb += b * b, shb += a * b, ++n;
            }
        if (n < 2) return 0.0;
        const double cov = shb / n - sh / n * sb / n, vh = shh / n - sh / n * sh / n, vb = sbb / n - sb / n * sb / n;
        return vh > 0 && vb > 0 ? cov / std::sqrt(vh * vb) : 0.0;
    };
    const double builtin = reshadedCorrelation(out);
    std::printf("forehead: re-shaded height vs the photo, built-in face, defaults: corr %.3f\n", builtin);
    // The ICT neutral face (an adult's shape: camera fit 9.5 px instead of 15.7, a light
    // estimate from the upper left at 41 deg instead of a grazing one) with the real-photo
    // smoothing flags.
    const std::string ict = data + "/ict-facekit/";
    if (!fs::is_regular_file(ict + "generic_neutral_mesh.obj")) return;
    auto runIct = [&](const std::string& name, const std::string& flags) {
        const fs::path o = dir / name;
        const ToolRun ri = run("--image " + data + "/photos/biden.jpg --mesh " + ict + "generic_neutral_mesh.obj --units cm " +
                               "--landmark-vertices " + ict + "vertex_indices.json --camera fit --exemplars " +
                               (dir / "exemplars").string() + " --out " + o.string() + " --preview" + flags);
        std::printf("%s", ri.out.c_str());
        EXPECT_EQ(ri.code, 0) << ri.out << ri.err;
        return ri.code == 0 ? reshadedCorrelation(o) : 0.0;
    };
    const double ictDefaults = runIct("out_ict", "");
    std::printf("forehead: re-shaded height vs the photo, ICT neutral, defaults: corr %.3f\n", ictDefaults);
    const double ictSmooth = runIct("out_ict_smooth", " --edge-smooth 1.5 --photo-smooth 1");
    std::printf("forehead: re-shaded height vs the photo, ICT neutral, --edge-smooth 1.5 --photo-smooth 1: corr %.3f\n",
                ictSmooth);
    // measured 0.755 (built-in face with defaults 0.603): the README's route for portraits
    EXPECT_GE(ictSmooth, 0.65);
    EXPECT_GT(ictSmooth, builtin);
}

// A plain photo and nothing else, as a person would try first: the defaults come from the
// repository's data/ (ICT face model, Lee Perry-Smith exemplars), the face model is
// fitted to dlib's landmarks (--mesh fit, the default), and the report gives the fit.
// The photo is a face-lab render of the ICT mean face with furrows 0.3-1 mm deep.
TEST(WrinkleSynthCli, PlainPhotoWithDefaultsFitsTheFaceModel) {
    if (!fs::is_regular_file(defaultLandmarkModelPath())) GTEST_SKIP() << "dlib landmark model missing";
    const fs::path dir = test::tempDir("wrinkle_synth_cli_fit");
    const FaceModel model = loadDefaultFaceModel();
    Rig rig = model.rig;
    rig.names.clear();
    rig.deltas.clear();
    WrinkleFieldOptions wo;
    wo.minDepthMm = 0.3;
    wo.maxDepthMm = 1.0;
    const WrinkleField field = generateWrinkleField(rig.neutral, rig.landmarkVertices, wo);
    Camera cam;
    cam.intrinsics.width = 600;
    cam.intrinsics.height = 750;
    cam.intrinsics.fx = cam.intrinsics.fy = 1300;
    cam.intrinsics.cx = 299.5;
    cam.intrinsics.cy = 374.5;
    cam.worldToCamera = frontalHeadPose(rig, 0.55, 10.0, 0.0);
    RenderOptions ro;
    ro.heightMap = field.heightMm;
    const std::string photo = (dir / "ict_photo.png").string();
    writeImage(photo, render(rig.neutral, cam, ro).rgb);
    const std::string env = "env -u WRINKLE_DATA_DIR -u WRINKLE_DEFAULTS_DIR ";
    const fs::path out = dir / "out";
    const std::string cmd = env + test::toolPath("wrinkle-synth") + " run --image " + photo + " --out " + out.string() +
                            " > " + (dir / "o.txt").string() + " 2>&1";
    const int s = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(s) && WEXITSTATUS(s) == 0) << slurp(dir / "o.txt");
    for (const char* n : {"wrinkled.obj", "fitted.obj", "height.exr", "report.json"})
        EXPECT_TRUE(fs::is_regular_file(out / n)) << n;
    const nlohmann::json rep = readJson((out / "report.json").string());
    ASSERT_TRUE(rep.contains("face_fit")) << rep.dump();
    EXPECT_LT(rep["face_fit"]["landmark_rms_px"].get<double>(), 15.0) << rep["face_fit"].dump();
    EXPECT_LE(rep["face_fit"]["landmark_rms_px"].get<double>(), rep["face_fit"]["mean_face_rigid_rms_px"].get<double>());
    // the identity prior the fit used: the fixed one (FaceFitOptions::identityFromNoise is opt-in)
    EXPECT_EQ(rep["face_fit"]["landmark_noise_px"].get<double>(), 0.0) << rep["face_fit"].dump();
    EXPECT_EQ(rep["face_fit"]["identity_prior_std"].get<double>(), FaceFitOptions().identitySigma) << rep["face_fit"].dump();
    EXPECT_EQ(rep["faces"].size(), 1u);
    EXPECT_EQ(readMesh((out / "fitted.obj").string()).numVertices(), model.numVertices());
    EXPECT_GT(rep["height_mm"]["span"].get<double>(), 0.2) << rep["height_mm"].dump();
    EXPECT_GT(rep["displace"]["displaced_vertices"].get<int>(), 100);
    // each region's depth scale says whether it is a measurement or a bound
    ASSERT_TRUE(rep.contains("height_from_shading")) << rep.dump();
    for (const auto& h : rep["height_from_shading"]) {
        ASSERT_TRUE(h.contains("at_bound") && h.contains("unbounded_scale")) << h.dump();
        if (h["estimated"].get<bool>() && !h["at_bound"].get<bool>()) {
            EXPECT_DOUBLE_EQ(h["scale"].get<double>(), h["unbounded_scale"].get<double>()) << h.dump();
        }
    }
    // a negative depth bound: a clear error, nothing written
    const fs::path outNeg = dir / "out_negdepth";
    const ToolRun neg = run("--image " + photo + " --max-depth -1 --out " + outNeg.string());
    EXPECT_EQ(neg.code, 2) << neg.err;
    EXPECT_NE(neg.err.find("--max-depth"), std::string::npos) << neg.err;
    EXPECT_TRUE(emptyOrAbsent(outNeg));

    // a face the photo does not have: a clear error, nothing written
    const fs::path out2 = dir / "out_face3";
    const ToolRun bad = run("--image " + photo + " --face 3 --out " + out2.string());
    EXPECT_EQ(bad.code, 2) << bad.err;
    EXPECT_NE(bad.err.find("face 3 asked for"), std::string::npos) << bad.err;
    EXPECT_TRUE(emptyOrAbsent(out2));
    // the defaults overridden to a folder without them: exit 3 naming what is missing
    const fs::path out3 = dir / "out_nodata";
    const std::string cmd3 = "WRINKLE_DEFAULTS_DIR=" + (dir / "nothing").string() + " " + test::toolPath("wrinkle-synth") +
                             " run --image " + photo + " --out " + out3.string() + " > " + (dir / "o3.txt").string() + " 2>&1";
    const int s3 = std::system(cmd3.c_str());
    EXPECT_TRUE(WIFEXITED(s3) && WEXITSTATUS(s3) == 3) << slurp(dir / "o3.txt");
    EXPECT_NE(slurp(dir / "o3.txt").find("default data not found"), std::string::npos) << slurp(dir / "o3.txt");
    EXPECT_TRUE(emptyOrAbsent(out3));
    fs::remove_all(dir);
}
