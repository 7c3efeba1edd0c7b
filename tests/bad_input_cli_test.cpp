// The input-class x tool table (issue 10): a bad-input corpus generated into a
// temporary folder (truncated / corrupt PNG, JPG, EXR, OBJ, PLY, OFF, JSON; wrong
// channel counts and bit depths; zero-size and huge dimensions; NaN/Inf; out-of-
// range indices; degenerate meshes; empty exemplar sets; rigs whose expressions
// disagree in vertex count; TUM folders with missing or unmatched frames), and
// every CLI that reads that kind of file run on it. Each refusal must be one line
// on stderr naming the file, a documented exit code (2 bad input, 3 unreadable
// file), and no output left behind. The table is printed and written to
// <build>/bad_input_table/<test>.md (header: | input class | tool | exit | message |).
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "cli_support.hpp"
#include "displace_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

void writeText(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream os(p, std::ios::binary);
    os << text;
}

std::string firstBytes(const fs::path& p, size_t n) { return test::readText(p).substr(0, n); }

std::string be32(unsigned v) {
    return {char(v >> 24), char((v >> 16) & 255), char((v >> 8) & 255), char(v & 255)};
}

/// A PNG whose IHDR claims w x h but whose data is a few bytes (never decodable in full).
std::string pngHeaderOnly(unsigned w, unsigned h, int bitDepth = 8, int colorType = 2) {
    std::string ihdr = "IHDR" + be32(w) + be32(h) + std::string{char(bitDepth), char(colorType), 0, 0, 0};
    return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + ihdr + be32(0) + be32(4) + "IDAT" + "\x78\x9c\x03\x00" +
           be32(0);
}

struct Corpus {
    fs::path dir;
    // good inputs
    std::string photo, mesh, camera, landmarks, exemplars, rig, tum;
};

const Corpus& corpus() {
    static Corpus c = [] {
        Corpus c;
        c.dir = test::tempDir("bad_input_cli");
        const fs::path d = c.dir;
        FaceLabOptions fo;
        fo.columns = 41;
        fo.rows = 33;
        const Rig rig = builtinFace(fo);
        c.mesh = (d / "good.obj").string();
        writeMesh(c.mesh, rig.neutral);
        cv::Mat photo(48, 64, CV_8UC3);
        cv::randu(photo, 0, 255);
        c.photo = (d / "good.png").string();
        writeImage(c.photo, photo);
        Camera cam;
        cam.intrinsics.width = 64;
        cam.intrinsics.height = 48;
        cam.intrinsics.fx = cam.intrinsics.fy = 80;
        cam.intrinsics.cx = 31.5;
        cam.intrinsics.cy = 23.5;
        c.camera = (d / "camera.json").string();
        writeJson(c.camera, toJson(cam));
        c.landmarks = (d / "landmarks.json").string();
        writeJson(c.landmarks, nlohmann::json(rig.landmarkVertices));
        c.exemplars = (d / "exemplars").string();
        test::skinPatchExemplars(48).save(c.exemplars);
        c.rig = (d / "rig").string();
        writeRigFolder(c.rig, rig);
        return c;
    }();
    return c;
}

struct Row {
    std::string inputClass, tool, file;  // file: the bad file/folder the message must name
    std::vector<std::string> args;       // after the tool path
    std::string out;                     // output that must not exist afterwards ("" = none)
    std::set<int> codes;                 // allowed exit codes
    std::string needle;                  // also required in the output ("" = none)
    Row(std::string cls, std::string t, std::string f, std::vector<std::string> a, std::string o,
        std::set<int> c = {2, 3}, std::string n = "")
        : inputClass(std::move(cls)), tool(std::move(t)), file(std::move(f)), args(std::move(a)), out(std::move(o)),
          codes(std::move(c)), needle(std::move(n)) {}
};

std::string abridge(std::string s, size_t n = 110) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    for (char& ch : s)
        if (ch == '\n') ch = ' ';
    for (char& ch : s)
        if (ch == '|') ch = '/';
    const std::string dir = corpus().dir.string() + "/";
    for (size_t at = s.find(dir); at != std::string::npos; at = s.find(dir)) s.erase(at, dir.size());
    if (s.size() > n) s = s.substr(0, n - 3) + "...";
    return s;
}

// One file per test (ctest runs each test in its own process, so one shared file would
// keep only the last test's rows): <build>/bad_input_table/<Suite.Test>.md; the whole
// table is `cat <build>/bad_input_table/*.md`.
void tableLine(const std::string& line) {
    static std::set<std::string> started;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "rows";
    const fs::path dir = fs::path(WRINKLE_BUILD_DIR) / "bad_input_table";
    fs::create_directories(dir);
    const bool first = started.insert(name).second;
    std::ofstream os(dir / (name + ".md"), first ? std::ios::trunc : std::ios::app);
    os << line << "\n";
    std::printf("%s\n", line.c_str());
}

void check(const Row& r) {
    const Corpus& c = corpus();
    // "tool [subcommand] [--flag ...]": the flags in the label only say which input is bad
    std::istringstream words(r.tool);
    std::string exe, sub;
    words >> exe >> sub;
    std::vector<std::string> argv{test::toolPath(exe)};
    if (!sub.empty() && sub[0] != '-') argv.push_back(sub);
    for (const auto& a : r.args) argv.push_back(a);
    const test::ChildResult res = test::runChild(argv, c.dir, "row");
    const std::string who = r.inputClass + " x " + r.tool;
    EXPECT_EQ(res.signal, 0) << who << ": crashed with signal " << res.signal << "\n" << res.err;
    EXPECT_TRUE(r.codes.count(res.code)) << who << ": exit " << res.code << "\n" << res.out << res.err;
    const bool refused = res.code != 0;
    if (refused) {
        std::string err = res.err;
        while (!err.empty() && err.back() == '\n') err.pop_back();
        EXPECT_EQ(err.find('\n'), std::string::npos) << who << ": not one line:\n" << res.err;
        EXPECT_NE(res.err.find(fs::path(r.file).filename().string()), std::string::npos)
            << who << ": the message does not name " << r.file << ":\n" << res.err;
        EXPECT_NE(res.err.find(": error: "), std::string::npos) << who << ": " << res.err;
    }
    if (!r.needle.empty()) {
        EXPECT_NE((res.out + res.err).find(r.needle), std::string::npos) << who << ": expected '" << r.needle << "'\n"
                                                                        << res.out << res.err;
    }
    if (!r.out.empty() && refused) {
        std::error_code ec;
        EXPECT_TRUE(!fs::exists(r.out, ec) || (fs::is_directory(r.out, ec) && fs::is_empty(r.out, ec)))
            << who << ": left " << r.out << " behind";
    }
    std::string msg = refused ? res.err : res.out;
    if (refused) {
        const auto at = msg.find(": error: ");
        if (at != std::string::npos) msg = msg.substr(at + 9);
    } else if (!r.needle.empty() && res.err.find(r.needle) != std::string::npos) {
        // processed with a note: the note line is the outcome worth listing
        const size_t at = res.err.rfind('\n', res.err.find(r.needle));
        const size_t from = at == std::string::npos ? 0 : at + 1;
        msg = "processed; " + res.err.substr(from, res.err.find('\n', from) - from);
    } else {
        const auto at = msg.rfind("face-track:");
        if (at != std::string::npos) msg = msg.substr(at);
    }
    tableLine("| " + r.inputClass + " | " + r.tool + " | " + std::to_string(res.code) + " | " + abridge(msg) + " |");
}

int counter = 0;
std::string outPath(const std::string& ext = "") {
    return (corpus().dir / ("out" + std::to_string(++counter) + ext)).string();
}

/// Every mesh-reading CLI on `file`.
void meshRows(const std::string& cls, const std::string& file, bool smoothToo) {
    const Corpus& c = corpus();
    std::string o = outPath();
    check({cls, "wrinkle-synth run", file,
           {"--image", c.photo, "--mesh", file, "--camera", c.camera, "--exemplars", c.exemplars, "--landmark-vertices",
            c.landmarks, "--out", o},
           o});
    o = outPath();
    check({cls, "wrinkle-extract", file, {"--mesh", file, "--texture", c.photo, "--smooth", c.mesh, "--units", "mm", "--out", o},
           o});
    if (smoothToo) {
        o = outPath();
        check({cls, "wrinkle-extract --smooth", file,
               {"--mesh", c.mesh, "--texture", c.photo, "--smooth", file, "--units", "mm", "--out", o}, o});
    }
    o = outPath(".png");
    check({cls, "facelab preview", file, {file, "--out", o}, o});
}

/// Every colour-image-reading CLI on `file`.
void imageRows(const std::string& cls, const std::string& file) {
    const Corpus& c = corpus();
    std::string o = outPath();
    check({cls, "wrinkle-synth detect", file, {"--image", file, "--out", o, "--landmarks", c.landmarks}, o});
    o = outPath();
    check({cls, "wrinkle-synth run", file,
           {"--image", file, "--mesh", c.mesh, "--camera", c.camera, "--exemplars", c.exemplars, "--landmark-vertices",
            c.landmarks, "--out", o},
           o});
    o = outPath(".exr");
    check({cls, "wrinkle-synth synth", file, {"--input", file, "--exemplars", c.exemplars, "--out", o}, o});
    o = outPath(".exr");
    check({cls, "wrinkle-synth synth --mask", file, {"--input", c.photo, "--mask", file, "--exemplars", c.exemplars, "--out", o},
           o});
    o = outPath();
    check({cls, "wrinkle-extract --texture", file,
           {"--mesh", c.mesh, "--texture", file, "--smooth", c.mesh, "--units", "mm", "--out", o}, o});
}

/// Every exemplar-set-reading CLI on folder `dir` (the message names `file`).
void exemplarRows(const std::string& cls, const std::string& dir, const std::string& file) {
    const Corpus& c = corpus();
    std::string o = outPath(".exr");
    check({cls, "wrinkle-synth synth", file, {"--input", c.photo, "--exemplars", dir, "--out", o}, o});
    o = outPath();
    check({cls, "wrinkle-synth run", file,
           {"--image", c.photo, "--mesh", c.mesh, "--camera", c.camera, "--exemplars", dir, "--landmark-vertices",
            c.landmarks, "--out", o},
           o});
}

/// Every rig-reading CLI on folder `dir`.
void rigRows(const std::string& cls, const std::string& dir, const std::string& file) {
    std::string o = outPath();
    check({cls, "face-track run", file, {"--rig", dir, "--source", "tum:" + corpus().dir.string() + "/no_such_tum", "--out", o},
           o});
    o = outPath();
    check({cls, "face-track build-rig --template", file,
           {"--template", dir, "--captures", corpus().dir.string() + "/no_such_captures", "--out", o}, o});
}

/// A TUM folder of `n` 640x480 depth frames (zeros: no face), with rgb.txt.
fs::path tumFolder(const std::string& name, int n, bool rgb = true) {
    const fs::path d = corpus().dir / name;
    fs::create_directories(d / "depth");
    fs::create_directories(d / "rgb");
    std::ofstream dl(d / "depth.txt"), rl(d / "rgb.txt");
    dl << "# depth maps\n";
    rl << "# color images\n";
    for (int i = 0; i < n; ++i) {
        const std::string ts = std::to_string(1.0 + i / 30.0);
        writeDepthPng((d / "depth" / (std::to_string(i) + ".png")).string(), cv::Mat::zeros(480, 640, CV_32F), 0.2);
        dl << ts << " depth/" << i << ".png\n";
        if (rgb) {
            writeImage((d / "rgb" / (std::to_string(i) + ".png")).string(), cv::Mat::zeros(480, 640, CV_8UC3));
            rl << ts << " rgb/" << i << ".png\n";
        }
    }
    return d;
}

fs::path meshCorpus() {
    const fs::path d = corpus().dir / "mesh";
    fs::create_directories(d);
    const std::string good = test::readText(corpus().mesh);
    writeText(d / "truncated.obj", good.substr(0, good.size() / 2) + "\nf 1/1 2/");
    writeText(d / "empty.obj", "");
    writeText(d / "nan_vertex.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    writeText(d / "inf_vertex.off", "OFF\n3 1 0\n0 0 0\n1e999 0 0\n0 1 0\n3 0 1 2\n");
    writeText(d / "index_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    writeText(d / "degenerate.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n");
    writeText(d / "no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    writeText(d / "index_range.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                     "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                     "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    writeText(d / "truncated.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
                                   "property float y\nproperty float z\nelement face 50\n"
                                   "property list uchar int vertex_indices\nend_header\n" + std::string(40, '\0'));
    writeText(d / "huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                              "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                              "end_header\n");
    writeText(d / "garbage.ply", "ply\n\x01\x02\x03 not a header\n");
    writeText(d / "mesh.stl", "solid x\nendsolid x\n");
    return d;
}

}  // namespace

TEST(BadInputCli, MeshesObjOff) {
    const fs::path d = meshCorpus();
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"truncated OBJ", "truncated.obj"},       {"empty OBJ (0 bytes)", "empty.obj"},
        {"NaN vertex (OBJ)", "nan_vertex.obj"},   {"Inf vertex (OFF)", "inf_vertex.off"},
        {"face index out of range (OBJ)", "index_range.obj"}, {"degenerate mesh (zero-area)", "degenerate.obj"},
        {"mesh without faces (OBJ)", "no_faces.obj"}, {"unsupported mesh format (.stl)", "mesh.stl"},
    };
    for (size_t i = 0; i < cases.size(); ++i) meshRows(cases[i].first, (d / cases[i].second).string(), i < 3);
}

// Non-manifold meshes (a fin: an edge shared by three triangles; a bow-tie vertex;
// a duplicate triangle) are legal input: scans often have a few. Every mesh-reading
// CLI processes them (exit 0, output written) and says so in one note line naming
// the file.
TEST(BadInputCli, NonManifoldMeshesAreProcessedWithANote) {
    const Corpus& c = corpus();
    FaceMesh m = readMesh(c.mesh, "mm");
    const int nv = m.numVertices(), nf = int(m.triangles.rows());
    const bool uvs = m.hasUvs();
    const Eigen::RowVector3i t = m.triangles.row(nf / 2);
    m.vertices.conservativeResize(nv + 3, 3);
    m.vertices.row(nv) = 0.5 * (m.vertices.row(t(0)) + m.vertices.row(t(1))) + Eigen::RowVector3d(0, 0, 2);
    m.vertices.row(nv + 1) = m.vertices.row(t(2)) + Eigen::RowVector3d(2, 2, 2);
    m.vertices.row(nv + 2) = m.vertices.row(t(2)) + Eigen::RowVector3d(-2, 2, 2);
    m.triangles.conservativeResize(nf + 3, 3);
    m.triangles.row(nf) << t(0), t(1), nv;          // fin on edge (t0, t1)
    m.triangles.row(nf + 1) << t(2), nv + 1, nv + 2;  // bow-tie at t2
    m.triangles.row(nf + 2) = m.triangles.row(0);     // duplicate
    if (uvs) {
        m.uvTriangles.conservativeResize(nf + 3, 3);
        const Eigen::RowVector3i u = m.uvTriangles.row(nf / 2);
        m.uvTriangles.row(nf) << u(0), u(1), u(2);
        m.uvTriangles.row(nf + 1) << u(2), u(2), u(2);
        m.uvTriangles.row(nf + 2) = m.uvTriangles.row(0);
    }
    m.normals.resize(0, 3);
    const MeshTopology topo = meshTopology(m.triangles, m.numVertices());
    ASSERT_EQ(topo.nonManifoldEdges, 2);  // the fin edge + the duplicate's interior edge (corner face)
    ASSERT_EQ(topo.nonManifoldVertices, 1);
    ASSERT_EQ(topo.duplicateTriangles, 1);
    const fs::path d = corpus().dir / "mesh";
    fs::create_directories(d);
    const std::string file = (d / "non_manifold.obj").string();
    writeMesh(file, m);
    const std::string note = "non_manifold.obj: 2 non-manifold edges, 1 non-manifold vertex, 1 duplicate triangle";
    const std::string cls = "non-manifold mesh (fin, bow-tie, duplicate)";
    // one user box over the whole photo: detection finds nothing on the noise photo,
    // so the box makes synthesis, refinement and displacement run over the defects
    const std::string box = (d / "whole_photo_box.json").string();
    writeJson(box, {{"boxes", {{0, 0, 64, 48}}}});
    std::string o = outPath();
    check({cls, "wrinkle-synth run", file,
           {"--image", c.photo, "--mesh", file, "--camera", c.camera, "--exemplars", c.exemplars, "--landmark-vertices",
            c.landmarks, "--regions", box, "--fill-user-boxes", "--out", o},
           "", {0}, note});
    ASSERT_TRUE(fs::exists(fs::path(o) / "wrinkled.obj"));
    const FaceMesh w = readMesh((fs::path(o) / "wrinkled.obj").string(), "mm");
    EXPECT_GT(w.numVertices(), m.numVertices());  // refined
    EXPECT_TRUE(w.vertices.allFinite());
    EXPECT_GT(meshTopology(w.triangles, w.numVertices()).nonManifoldEdges, 0);  // kept, not "repaired" silently
    o = outPath();
    check({cls, "wrinkle-extract", file,
           {"--mesh", file, "--texture", c.photo, "--smooth", c.mesh, "--units", "mm", "--crop", "200,200,300,300", "--out", o},
           "", {0}, note});
    EXPECT_TRUE(fs::exists(fs::path(o) / "manifest.json"));
    o = outPath(".png");
    check({cls, "facelab preview", file, {file, "--out", o}, "", {0}, note});
    EXPECT_TRUE(fs::exists(o));
}

TEST(BadInputCli, MeshesPly) {
    const fs::path d = meshCorpus();
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"face index out of range (PLY)", "index_range.ply"}, {"truncated binary PLY", "truncated.ply"},
        {"huge element count (PLY)", "huge.ply"},             {"corrupt PLY header", "garbage.ply"},
    };
    for (size_t i = 0; i < cases.size(); ++i) meshRows(cases[i].first, (d / cases[i].second).string(), i == 0);
}

TEST(BadInputCli, Images) {
    const fs::path d = corpus().dir / "img";
    fs::create_directories(d);
    writeText(d / "truncated.png", firstBytes(corpus().photo, 60));
    writeText(d / "empty.png", "");
    writeText(d / "text.png", "this is not an image\n");
    writeText(d / "corrupt.jpg", std::string("\xFF\xD8\xFF\xE0\x00\x10JFIF\x00", 11) + std::string(200, '\x5a'));
    writeText(d / "huge.png", pngHeaderOnly(20000, 20000));
    writeText(d / "huge.jpg", std::string("\xFF\xD8\xFF\xC0\x00\x11\x08\x4E\x20\x4E\x20\x03", 12) + std::string(64, '\0'));
    writeText(d / "zero.png", pngHeaderOnly(0, 0));
    writeImage((d / "small_mask.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(255)));
    writeImage((d / "one_pixel.png").string(), cv::Mat(1, 1, CV_8UC3, cv::Scalar(90, 90, 90)));
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"truncated PNG", "truncated.png"},      {"empty PNG (0 bytes)", "empty.png"},
        {"text named .png", "text.png"},          {"corrupt JPG", "corrupt.jpg"},
        {"huge PNG (20000^2 header)", "huge.png"}, {"huge JPG (20000^2 header)", "huge.jpg"},
        {"zero-size PNG (0x0 header)", "zero.png"},
    };
    for (const auto& [cls, name] : cases) imageRows(cls, (d / name).string());
    // a 1x1 photo (its size differs from the camera's) and a mask of another size than the input
    const std::string one = (d / "one_pixel.png").string(), small = (d / "small_mask.png").string();
    std::string o = outPath();
    check({"1x1 photo (camera is 64x48)", "wrinkle-synth run", one,
           {"--image", one, "--mesh", corpus().mesh, "--camera", corpus().camera, "--exemplars", corpus().exemplars,
            "--landmark-vertices", corpus().landmarks, "--out", o},
           o});
    o = outPath(".exr");
    check({"mask size differs from the input", "wrinkle-synth synth --mask", small,
           {"--input", corpus().photo, "--mask", small, "--exemplars", corpus().exemplars, "--out", o}, o});
}

TEST(BadInputCli, ExrAndExemplarSets) {
    const Corpus& c = corpus();
    const fs::path d = c.dir / "exr";
    fs::create_directories(d);
    std::string exr;
    for (const auto& e : fs::directory_iterator(c.exemplars))
        if (e.path().extension() == ".exr") exr = e.path().filename().string();
    ASSERT_FALSE(exr.empty());
    // gradient EXR inputs of synth
    const std::string full = test::readText(fs::path(c.exemplars) / exr);
    writeText(d / "truncated.exr", full.substr(0, full.size() / 2));
    writeText(d / "text.exr", "v/1\x01 not an EXR at all");
    ExrImage onlyH;
    onlyH.add("h", cv::Mat(8, 8, CV_32F, cv::Scalar(0)));
    writeExr((d / "only_h.exr").string(), onlyH);
    for (const auto& [cls, name] :
         std::vector<std::pair<std::string, std::string>>{{"truncated EXR", "truncated.exr"},
                                                          {"not an EXR", "text.exr"},
                                                          {"EXR without gx/gy channels", "only_h.exr"}}) {
        const std::string f = (d / name).string(), o = outPath(".exr");
        check({cls, "wrinkle-synth synth", f, {"--input", f, "--exemplars", c.exemplars, "--out", o}, o});
    }
    // exemplar sets
    auto copySet = [&](const std::string& name) {
        const fs::path s = c.dir / name;
        fs::remove_all(s);
        fs::copy(c.exemplars, s);
        return s;
    };
    fs::path s = copySet("set_truncated_exr");
    writeText(s / exr, full.substr(0, full.size() / 3));
    exemplarRows("exemplar set: truncated EXR", s.string(), exr);
    s = copySet("set_nan_height");
    {
        ExrImage e = readExr((s / exr).string());
        for (size_t i = 0; i < e.names.size(); ++i)
            if (e.names[i] == "h") e.channels[i].at<float>(e.height() / 2, e.width() / 2) = std::numeric_limits<float>::quiet_NaN();
        writeExr((s / exr).string(), e);
    }
    exemplarRows("exemplar set: NaN height", s.string(), exr);
    s = copySet("set_missing_exr");
    fs::remove(s / exr);
    exemplarRows("exemplar set: EXR missing", s.string(), exr);
    s = copySet("set_empty_list");
    writeJson((s / "manifest.json").string(), {{"exemplars", nlohmann::json::array()}});
    exemplarRows("exemplar set: empty list", s.string(), "manifest.json");
    s = copySet("set_manifest_types");
    {
        nlohmann::json mm = readJson((s / "manifest.json").string());
        mm["exemplars"][0]["file"] = 5;
        writeJson((s / "manifest.json").string(), mm);
    }
    exemplarRows("exemplar set: manifest 'file' is a number", s.string(), "manifest.json");
    s = copySet("set_bad_manifest");
    writeText(s / "manifest.json", "{\"exemplars\": [ {\"file\": ");
    exemplarRows("exemplar set: truncated manifest JSON", s.string(), "manifest.json");
    s = c.dir / "set_empty_folder";
    fs::create_directories(s);
    exemplarRows("exemplar set: empty folder", s.string(), "set_empty_folder");
    exemplarRows("exemplar set: no such folder", (c.dir / "no_such_set").string(), "no_such_set");
}

TEST(BadInputCli, JsonInputs) {
    const Corpus& c = corpus();
    const fs::path d = c.dir / "json";
    fs::create_directories(d);
    const std::string cam = test::readText(c.camera);
    writeText(d / "truncated_camera.json", cam.substr(0, cam.size() / 2));
    nlohmann::json j = readJson(c.camera);
    j["fx"] = "525";
    writeJson((d / "string_fx.json").string(), j);
    writeText(d / "overflow_fx.json", "{\"fx\": 1e999, \"fy\": 80, \"cx\": 31.5, \"cy\": 23.5, \"width\": 64, \"height\": 48}");
    j = readJson(c.camera);
    j["width"] = 0;
    writeJson((d / "zero_width.json").string(), j);
    j = readJson(c.camera);
    j["rotation"] = {1, 0, 0, 0, 1, 0, 0, 0, 5};
    writeJson((d / "bad_rotation.json").string(), j);
    for (const auto& [cls, name] : std::vector<std::pair<std::string, std::string>>{
             {"truncated camera JSON", "truncated_camera.json"},
             {"camera: string where a number belongs", "string_fx.json"},
             {"camera: number overflows (1e999)", "overflow_fx.json"},
             {"camera: zero width", "zero_width.json"},
             {"camera: rotation not orthonormal", "bad_rotation.json"}}) {
        const std::string f = (d / name).string(), o = outPath();
        check({cls, "wrinkle-synth run --camera", f,
               {"--image", c.photo, "--mesh", c.mesh, "--camera", f, "--exemplars", c.exemplars, "--landmark-vertices",
                c.landmarks, "--out", o},
               o});
    }
    // landmark vertices: out of range, wrong type
    std::vector<int> lm = readJson(c.landmarks).get<std::vector<int>>();
    lm[5] = 999999;
    writeJson((d / "lmv_range.json").string(), nlohmann::json(lm));
    writeJson((d / "lmv_strings.json").string(), nlohmann::json({"a", "b"}));
    writeJson((d / "lmv_short.json").string(), nlohmann::json({1, 2, 3}));
    for (const auto& [cls, name] : std::vector<std::pair<std::string, std::string>>{
             {"landmark vertex out of range", "lmv_range.json"},
             {"landmark vertices not integers", "lmv_strings.json"},
             {"3 landmark vertices, not 68", "lmv_short.json"}}) {
        const std::string f = (d / name).string(), o = outPath();
        check({cls, "wrinkle-synth run --landmark-vertices", f,
               {"--image", c.photo, "--mesh", c.mesh, "--camera", c.camera, "--exemplars", c.exemplars,
                "--landmark-vertices", f, "--out", o},
               o});
    }
    // image landmarks and user boxes for detect
    writeJson((d / "lm_5.json").string(), {{"points", {{1, 2}, {3, 4}, {5, 6}, {7, 8}, {9, 10}}}});
    writeText(d / "lm_truncated.json", "{\"points\": [[1, 2], [3");
    writeJson((d / "boxes_bad.json").string(), {{"regions", "not a list"}});
    for (const auto& [cls, name] : std::vector<std::pair<std::string, std::string>>{
             {"5 image landmarks, not 68", "lm_5.json"}, {"truncated landmarks JSON", "lm_truncated.json"}}) {
        const std::string f = (d / name).string(), o = outPath();
        check({cls, "wrinkle-synth detect --landmarks", f, {"--image", c.photo, "--landmarks", f, "--out", o}, o});
    }
    {
        const std::string f = (d / "boxes_bad.json").string();
        std::string o = outPath();
        check({"regions JSON: 'regions' not a list", "wrinkle-synth detect --boxes", f,
               {"--image", c.photo, "--landmarks", c.landmarks, "--boxes", f, "--out", o}, o});
        o = outPath();
        check({"regions JSON: 'regions' not a list", "wrinkle-synth run --regions", f,
               {"--image", c.photo, "--mesh", c.mesh, "--camera", c.camera, "--exemplars", c.exemplars,
                "--landmark-vertices", c.landmarks, "--regions", f, "--out", o},
               o});
    }
}

TEST(BadInputCli, Rigs) {
    const Corpus& c = corpus();
    auto copyRig = [&](const std::string& name) {
        const fs::path r = c.dir / name;
        fs::remove_all(r);
        fs::copy(c.rig, r);
        return r;
    };
    // an expression with fewer vertices than the neutral
    fs::path r = copyRig("rig_vertex_count");
    const nlohmann::json m = readJson((r / "manifest.json").string());
    const std::string expr = m["expressions"][0]["file"].get<std::string>();
    {
        FaceMesh e = readMesh((r / expr).string());
        FaceMesh cut;
        cut.vertices = e.vertices.topRows(e.numVertices() - 10);
        std::vector<int> keep;
        for (int t = 0; t < e.numTriangles(); ++t)
            if (e.triangles.row(t).maxCoeff() < cut.numVertices()) keep.push_back(t);
        cut.triangles.resize(Eigen::Index(keep.size()), 3);
        for (size_t i = 0; i < keep.size(); ++i) cut.triangles.row(Eigen::Index(i)) = e.triangles.row(keep[i]);
        fs::remove(r / expr);
        writeMesh((r / expr).string(), cut);
    }
    rigRows("rig: expression vertex count differs", r.string(), expr);
    r = copyRig("rig_no_manifest");
    fs::remove(r / "manifest.json");
    rigRows("rig: manifest missing", r.string(), "rig_no_manifest");
    r = copyRig("rig_truncated_manifest");
    writeText(r / "manifest.json", test::readText(fs::path(c.rig) / "manifest.json").substr(0, 100));
    rigRows("rig: truncated manifest", r.string(), "manifest.json");
    r = copyRig("rig_landmark_range");
    {
        nlohmann::json mm = readJson((r / "manifest.json").string());
        mm["landmarkVertices"][0] = 10000000;
        writeJson((r / "manifest.json").string(), mm);
    }
    rigRows("rig: landmark vertex out of range", r.string(), "manifest.json");
    r = copyRig("rig_nan_neutral");
    {
        std::string obj = test::readText(r / "neutral.obj");
        const auto at = obj.find("\nv ");
        obj.replace(at + 3, obj.find(' ', at + 3) - (at + 3), "nan");
        writeText(r / "neutral.obj", obj);
    }
    rigRows("rig: NaN vertex in the neutral", r.string(), "neutral.obj");
}

TEST(BadInputCli, TumFolders) {
    const Corpus& c = corpus();
    auto run = [&](const std::string& cls, const fs::path& dir, const std::string& file, std::set<int> codes,
                   const std::string& needle = "") {
        const std::string o = outPath();
        check({cls, "face-track run", file, {"--source", "tum:" + dir.string(), "--out", o, "--no-gltf"}, o, codes, needle});
        return o;
    };
    fs::path t = tumFolder("tum_no_depth_txt", 1);
    fs::remove(t / "depth.txt");
    run("TUM: depth.txt missing", t, "depth.txt", {3});
    t = tumFolder("tum_garbage_list", 1);
    writeText(t / "depth.txt", "# depth\nnot-a-time depth/0.png\n");
    run("TUM: depth.txt line not 'time file'", t, "depth.txt", {2});
    t = tumFolder("tum_empty_list", 0);
    run("TUM: depth.txt lists no frames", t, "tum_empty_list", {2});
    run("TUM: folder missing", c.dir / "no_such_tum", "no_such_tum", {3});
    // frames that are missing, corrupt, 8-bit, huge or without rgb are flagged and held,
    // not fatal: the run succeeds and the summary counts them
    t = tumFolder("tum_missing_frames", 4);
    fs::remove(t / "depth" / "1.png");
    fs::remove(t / "depth" / "2.png");
    std::string o = run("TUM: 2 of 4 depth files missing", t, "", {0}, "dropped 2");
    EXPECT_TRUE(fs::is_regular_file(fs::path(o) / "tracking.csv"));
    t = tumFolder("tum_corrupt_frames", 4);
    writeText(t / "depth" / "1.png", firstBytes(t / "depth" / "1.png", 50));
    writeText(t / "depth" / "2.png", pngHeaderOnly(20000, 20000, 16, 0));
    {
        cv::Mat rgb16(480, 640, CV_16UC3, cv::Scalar(1, 2, 3));
        cv::imwrite((t / "depth" / "3.png").string(), rgb16);  // 3 channels
    }
    o = run("TUM: truncated, huge and 3-channel depth PNGs", t, "", {0}, "corrupt 3");
    t = tumFolder("tum_unmatched_rgb", 3);
    writeText(t / "rgb.txt", "# color\n100.0 rgb/0.png\n");
    run("TUM: rgb timestamps unmatched", t, "", {0}, "unmatched 3");
    t = tumFolder("tum_all_missing", 3);
    for (int i = 0; i < 3; ++i) fs::remove(t / "depth" / (std::to_string(i) + ".png"));
    // nothing trackable: refused with the reason (issue 19), the summary still counts the frames
    run("TUM: every depth file missing", t, "tum_all_missing", {2}, "dropped 3");
    // build-rig on capture folders
    const fs::path caps = c.dir / "captures_no_neutral";
    fs::create_directories(caps / "smile");
    o = outPath();
    check({"captures: no 'neutral' capture", "face-track build-rig", "neutral",
           {"--captures", caps.string(), "--out", o}, o});
    const fs::path caps2 = c.dir / "captures_bad_neutral";
    fs::create_directories(caps2);
    fs::copy(c.dir / "tum_all_missing", caps2 / "neutral", fs::copy_options::recursive);
    o = outPath();
    check({"captures: neutral TUM with every frame missing", "face-track build-rig", "neutral",
           {"--captures", caps2.string(), "--out", o}, o});
    // the exemplar set for the wrinkled versions is read before any capture, so a bad one costs no build
    o = outPath();
    check({"captures: --exemplars folder missing", "face-track build-rig --exemplars", "no_such_exemplars",
           {"--captures", caps2.string(), "--exemplars", (c.dir / "no_such_exemplars").string(), "--out", o}, o});
}

// The compact face model (--model FILE.wfm, wrinkle-model info): truncated, altered,
// foreign and empty files are refused with one line naming the file (exit 2), before
// anything is written.
TEST(BadInputCli, FaceModels) {
    const Corpus& c = corpus();
    std::ifstream is(std::string(WRINKLE_SOURCE_DIR) + "/data/ict_face.wfm", std::ios::binary);
    const std::string good((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
    ASSERT_GT(good.size(), 1000u);
    std::string altered = good;
    altered[good.size() / 2] ^= 0x01;
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"face model: truncated", good.substr(0, good.size() - 7)},
        {"face model: one bit flipped", altered},
        {"face model: trailing bytes", good + "junk"},
        {"face model: not a model", std::string("v 0 0 0\nv 1 0 0\n")},
        {"face model: empty", std::string()},
    };
    int k = 0;
    for (const auto& [cls, bytes] : cases) {
        const std::string file = (c.dir / ("model" + std::to_string(k++) + ".wfm")).string();
        std::ofstream(file, std::ios::binary) << bytes;
        std::string o = outPath();
        check({cls, "wrinkle-synth run --model", file, {"--image", c.photo, "--model", file, "--out", o}, o, {2}});
        check({cls, "wrinkle-model info", file, {file}, "", {2}});
    }
}
