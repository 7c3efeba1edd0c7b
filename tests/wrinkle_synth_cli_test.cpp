// Integration tests of `wrinkle-synth run` on files: a face-lab photo with known
// wrinkles, bad inputs (clear errors, no output files left), and batch mode.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include "displace_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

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

ToolRun run(const std::string& args, const std::string& stdinFile = "") {
    const fs::path d = files().dir;
    const std::string cmd = test::toolPath("wrinkle-synth") + " run " + args + " > " + (d / "stdout.txt").string() + " 2> " +
                            (d / "stderr.txt").string() + (stdinFile.empty() ? "" : " < " + stdinFile);
    ToolRun r;
    const int s = std::system(cmd.c_str());
    r.code = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    r.out = slurp(d / "stdout.txt");
    r.err = slurp(d / "stderr.txt");
    return r;
}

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
    const nlohmann::json rep = readJson((out / "report.json").string());
    EXPECT_GT(rep["displace"]["added_vertices"].get<int>(), 0);
    EXPECT_LE(rep["displace"]["max_outside_mm"].get<double>(), 0.1);
    EXPECT_TRUE(emptyOrAbsent(out / ".staging"));
    for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().filename().string().rfind(".staging", 0), std::string::npos);
}

TEST(WrinkleSynthCli, MismatchedImageAndCameraIsAClearErrorWithNoOutputs) {
    const fs::path out = files().dir / "out_mismatch";
    const ToolRun r = run(common(out.string()) + " --camera " + files().wrongCamera);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("480x600 but camera"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(out));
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
    EXPECT_NE(r.out.find("batch: 2 job(s), 1 succeeded, 1 failed"), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("job 1"), std::string::npos) << r.err;
    EXPECT_TRUE(emptyOrAbsent(badOut));
    EXPECT_TRUE(fs::is_regular_file(okOut / "wrinkled.obj"));
    EXPECT_TRUE(fs::is_regular_file(okOut / "height.exr"));
}
