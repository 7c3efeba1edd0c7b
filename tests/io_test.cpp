// File formats: OBJ/PLY/OFF meshes, PNG/JPG, 16-bit depth PNG, EXR with named
// channels, JSON manifests, atomic writes, and rejection of bad files.
#include <gtest/gtest.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <dlfcn.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {
FaceMesh texturedMesh() {
    FaceMesh m;
    m.vertices.resize(4, 3);
    m.vertices << 0.1, 0.2, 0.3, 1.0 / 3.0, 0, 0, 1, 1e-7, 0, 0, 1, -2.5;
    m.triangles.resize(2, 3);
    m.triangles << 0, 1, 2, 0, 2, 3;
    m.uvs.resize(5, 2);
    m.uvs << 0, 0, 1, 0, 1, 1, 0, 1, 0.123456789, 0.5;
    m.uvTriangles.resize(2, 3);
    m.uvTriangles << 0, 1, 2, 4, 2, 3;  // a seam: vertex 0 has two UVs
    return m;
}
void writeText(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }
std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}
}  // namespace

class IoTest : public ::testing::Test {
protected:
    void SetUp() override { dir = wrinkle::test::tempDir(::testing::UnitTest::GetInstance()->current_test_info()->name()); }
    void TearDown() override { fs::remove_all(dir); }
    fs::path dir;
};

TEST_F(IoTest, ObjRoundTripIsExactWithPerCornerUvs) {
    const FaceMesh m = texturedMesh();
    const std::string p = (dir / "m.obj").string();
    writeMesh(p, m);
    const FaceMesh r = readMesh(p, "cm");
    EXPECT_EQ(r.units, "cm");
    EXPECT_EQ(r.vertices, m.vertices);
    EXPECT_EQ(r.triangles, m.triangles);
    EXPECT_EQ(r.uvs, m.uvs);
    EXPECT_EQ(r.uvTriangles, m.uvTriangles);
}

TEST_F(IoTest, ObjRoundTripIsExactForAnyDoubleOverSeveralWriteChunks) {
    // ~9 MB of text: the writer's buffer is flushed several times; values of every
    // magnitude and sign (shortest round-trip text must read back bit for bit).
    const int n = 150000;
    FaceMesh m;
    m.units = "mm";
    m.vertices.resize(n, 3);
    m.uvs.resize(n, 2);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> mant(-1.0, 1.0);
    std::uniform_int_distribution<int> expo(-300, 300);
    for (int i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) m.vertices(i, k) = std::ldexp(mant(rng), i % 7 == 0 ? expo(rng) : expo(rng) / 30);
        m.uvs(i, 0) = std::abs(mant(rng));
        m.uvs(i, 1) = i % 5 == 0 ? 0.0 : 1.0 / (i + 1);
    }
    m.vertices(0, 0) = std::numeric_limits<double>::denorm_min();
    m.vertices(1, 1) = -std::numeric_limits<double>::max();
    m.triangles.resize(n - 2, 3);
    m.uvTriangles.resize(n - 2, 3);
    for (int t = 0; t < n - 2; ++t) {
        m.triangles.row(t) << t, t + 1, t + 2;
        m.uvTriangles.row(t) << n - 1 - t, t, (t * 7) % n;
    }
    const std::string p = (dir / "big.obj").string();
    writeMesh(p, m);
    EXPECT_GT(fs::file_size(p), size_t(2) * (4u << 20));
    const FaceMesh r = readMesh(p, "mm");
    EXPECT_EQ(r.vertices, m.vertices);
    EXPECT_EQ(r.uvs, m.uvs);
    EXPECT_EQ(r.triangles, m.triangles);
    EXPECT_EQ(r.uvTriangles, m.uvTriangles);
}

TEST_F(IoTest, ObjQuadsAreTriangulatedAndNegativeIndicesResolved) {
    writeText(dir / "q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
                             "f 1/1/1 2/2/1 3/3/1 4/4/1\nf -4/-4 -2/-2 -1/-1\n");
    const FaceMesh r = readMesh((dir / "q.obj").string());
    EXPECT_EQ(r.numTriangles(), 3);
    EXPECT_TRUE(r.hasUvs());
    EXPECT_EQ(r.triangles(2, 2), 3);
}

TEST_F(IoTest, PlyAndOffRoundTripPositions) {
    const FaceMesh m = texturedMesh();
    for (const char* ext : {".ply", ".off"}) {
        const std::string p = (dir / (std::string("m") + ext)).string();
        writeMesh(p, m);
        const FaceMesh r = readMesh(p);
        ASSERT_EQ(r.numVertices(), 4) << ext;
        EXPECT_EQ(r.triangles, m.triangles) << ext;
        EXPECT_LT((r.vertices - m.vertices).cwiseAbs().maxCoeff(), 1e-6) << ext;
    }
}

TEST_F(IoTest, BadMeshesGiveTypedErrorsNamingTheFile) {
    const std::string missing = (dir / "none.obj").string();
    EXPECT_NE(errorOf([&] { readMesh(missing); }).find("none.obj"), std::string::npos);
    EXPECT_THROW(readMesh(missing), IoError);
    writeText(dir / "empty.obj", "# nothing\n");
    EXPECT_THROW(readMesh((dir / "empty.obj").string()), InvalidInputError);
    writeText(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    EXPECT_NE(errorOf([&] { readMesh((dir / "range.obj").string()); }).find("line 4"), std::string::npos);
    writeText(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    EXPECT_THROW(readMesh((dir / "nan.obj").string()), InvalidInputError);
    writeText(dir / "trunc.obj", "v 0 0 0\nv 1 0\n");
    EXPECT_THROW(readMesh((dir / "trunc.obj").string()), InvalidInputError);
    writeText(dir / "trunc.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n");
    EXPECT_THROW(readMesh((dir / "trunc.ply").string()), Error);
    writeText(dir / "m.stl", "solid\n");
    EXPECT_THROW(readMesh((dir / "m.stl").string()), InvalidInputError);
}

// Regressions found by tests/fuzz (scripts/fuzz.sh): each once hung or aborted.
TEST_F(IoTest, FuzzFindingsAreCleanErrors) {
    // An ASCII PLY with a non-numeric face index made OpenMesh's reader loop forever.
    writeText(dir / "hang.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                "0 0 0\n1 0 0\n0 1 0\n3 0 A 2\n");
    EXPECT_THROW(readMesh((dir / "hang.ply").string()), InvalidInputError);
    // Out-of-range indices in binary and ASCII PLY and in OFF.
    writeText(dir / "range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99\n");
    EXPECT_THROW(readMesh((dir / "range.off").string()), InvalidInputError);
    writeText(dir / "huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 40000000\nproperty float x\n"
                                "property float y\nproperty float z\nelement face 1\n"
                                "property list uchar int vertex_indices\nend_header\n");
    EXPECT_THROW(readMesh((dir / "huge.ply").string()), InvalidInputError);  // refused, not allocated
    // A vertex index far beyond any integer type (an undefined cast before the range check).
    writeText(dir / "bigindex.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                    "property float z\nelement face 1\nproperty list uchar float vertex_indices\n"
                                    "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5.5e41\n");
    EXPECT_THROW(readMesh((dir / "bigindex.ply").string()), InvalidInputError);
    // A number too large for a double made nlohmann throw out_of_range (an abort through the reader).
    writeText(dir / "overflow.json", "{\"fx\": 5555e555555555555555555555555555}");
    EXPECT_THROW(readJson((dir / "overflow.json").string()), InvalidInputError);
}

TEST_F(IoTest, PlyBinaryAndAsciiQuadsAndOffColours) {
    writeText(dir / "q.ply", "ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty double x\nproperty double y\n"
                             "property double z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\n"
                             "end_header\n0 0 0 5\n1 0 0 5\n1 1 0 5\n0 1 0 5\n4 0 1 2 3\n");
    const FaceMesh q = readMesh((dir / "q.ply").string());
    EXPECT_EQ(q.numTriangles(), 2);
    EXPECT_EQ(q.vertices(2, 1), 1.0);
    writeText(dir / "c.off", "COFF\n3 1 3\n0 0 0 255 0 0\n1 0 0 255 0 0\n0 1 0 255 0 0\n3 0 1 2 10 20 30\n");
    EXPECT_EQ(readMesh((dir / "c.off").string()).numTriangles(), 1);
}

TEST_F(IoTest, ExrRoundTripIsExactWithNamedChannels) {
    cv::Mat h(7, 11, CV_32F), gx(7, 11, CV_32F);
    cv::randu(h, -1.0, 1.0);
    cv::randn(gx, 0.0, 3.0);
    h.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();  // invalid marker survives
    ExrImage img;
    img.add("h", h);
    img.add("gx", gx);
    const std::string p = (dir / "e.exr").string();
    writeExr(p, img);
    const ExrImage r = readExr(p, {"h", "gx"});
    EXPECT_EQ(r.width(), 11);
    EXPECT_EQ(r.height(), 7);
    EXPECT_EQ(cv::norm(r.channel("gx"), gx, cv::NORM_INF), 0.0);
    EXPECT_TRUE(std::isnan(r.channel("h").at<float>(3, 4)));
    EXPECT_EQ(r.channel("h").at<float>(6, 10), h.at<float>(6, 10));
    EXPECT_THROW(readExr(p, {"gy"}), InvalidInputError);
    writeText(dir / "bad.exr", "not an exr");
    EXPECT_THROW(readExr((dir / "bad.exr").string()), IoError);
}

TEST_F(IoTest, ColorAndDepthImages) {
    cv::Mat bgr(5, 6, CV_8UC3, cv::Scalar(10, 20, 30));
    writeImage((dir / "c.png").string(), bgr);
    EXPECT_EQ(cv::norm(readColorImage((dir / "c.png").string()), bgr, cv::NORM_INF), 0.0);
    cv::Mat rgba(5, 6, CV_16UC4, cv::Scalar(257 * 10, 257 * 20, 257 * 30, 65535));
    cv::imwrite((dir / "c16.png").string(), rgba);
    const cv::Mat r = readColorImage((dir / "c16.png").string());
    EXPECT_EQ(r.type(), CV_8UC3);
    EXPECT_EQ(r.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
    cv::Mat depth(4, 4, CV_32F, cv::Scalar(0.75f));
    depth.at<float>(1, 1) = 0;
    writeDepthPng((dir / "d.png").string(), depth, 0.2);  // TUM: 5000 units per metre
    const cv::Mat d = readDepthPng((dir / "d.png").string(), 0.2);
    EXPECT_NEAR(d.at<float>(0, 0), 0.75f, 1e-6);
    EXPECT_EQ(d.at<float>(1, 1), 0.0f);
    EXPECT_THROW(readDepthPng((dir / "c.png").string()), InvalidInputError);  // 8-bit colour is not depth
    writeText(dir / "t.png", "\x89PNG\r\n\x1a\n truncated");
    EXPECT_THROW(readColorImage((dir / "t.png").string()), IoError);
    EXPECT_THROW(readColorImage((dir / "missing.png").string()), IoError);
}

namespace {
cv::Mat noiseImage(int type, unsigned seed) {
    cv::Mat m(37, 53, type);  // odd sizes: row padding and chroma subsampling edges
    cv::RNG rng(seed);
    if (CV_MAT_DEPTH(type) == CV_16U) rng.fill(m, cv::RNG::UNIFORM, 0, 65536);
    else rng.fill(m, cv::RNG::UNIFORM, 0, 256);
    return m;
}
std::vector<unsigned char> bytesOf(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void writeBytes(const fs::path& p, const std::vector<unsigned char>& b) {
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
}  // namespace

// libwrinkle decodes PNG itself (libpng): the pixels must be what cv::imread gives.
TEST_F(IoTest, PngReadAndWriteMatchOpenCv) {
    for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4}) {
        SCOPED_TRACE(cv::typeToString(type));
        const cv::Mat img = noiseImage(type, static_cast<unsigned>(type) + 1);
        const std::string byCv = (dir / "cv.png").string(), byUs = (dir / "us.png").string();
        ASSERT_TRUE(cv::imwrite(byCv, img));
        const cv::Mat ours = readImageUnchanged(byCv), theirs = cv::imread(byCv, cv::IMREAD_UNCHANGED);
        ASSERT_EQ(ours.type(), theirs.type());
        EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0);
        EXPECT_EQ(cv::norm(ours, img, cv::NORM_INF), 0.0);
        writeImage(byUs, img);  // our encoder, OpenCV's decoder
        const cv::Mat back = cv::imread(byUs, cv::IMREAD_UNCHANGED);
        ASSERT_EQ(back.type(), type);
        EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
        const cv::Mat grey = readGrayImage(byCv), greyCv = cv::imread(byCv, cv::IMREAD_GRAYSCALE);
        ASSERT_EQ(grey.type(), CV_8UC1);
        EXPECT_LE(cv::norm(grey, greyCv, cv::NORM_INF), 1.0);  // OpenCV converts 16-bit colour in libpng, we after
    }
    // 16-bit depth PNG, as readDepthPng reads it
    const cv::Mat d16 = noiseImage(CV_16UC1, 7);
    ASSERT_TRUE(cv::imwrite((dir / "d.png").string(), d16));
    const cv::Mat d = readDepthPng((dir / "d.png").string(), 1.0);
    cv::Mat expect;
    cv::imread((dir / "d.png").string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE).convertTo(expect, CV_32F, 1e-3);
    EXPECT_EQ(cv::norm(d, expect, cv::NORM_INF), 0.0);
}

TEST_F(IoTest, JpegReadAndWriteMatchOpenCv) {
    for (int type : {CV_8UC1, CV_8UC3}) {
        SCOPED_TRACE(cv::typeToString(type));
        cv::Mat img = noiseImage(type, 3);
        cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);  // photo-like, so that JPEG keeps it close
        const std::string byCv = (dir / "cv.jpg").string(), byUs = (dir / "us.jpeg").string();
        ASSERT_TRUE(cv::imwrite(byCv, img));
        const cv::Mat ours = readImageUnchanged(byCv), theirs = cv::imread(byCv, cv::IMREAD_UNCHANGED);
        ASSERT_EQ(ours.type(), theirs.type());
        EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0);
        writeImage(byUs, img);
        const cv::Mat back = cv::imread(byUs, cv::IMREAD_UNCHANGED);
        ASSERT_EQ(back.type(), type);
        EXPECT_EQ(cv::norm(readImageUnchanged(byUs), back, cv::NORM_INF), 0.0);
        EXPECT_LT(cv::norm(back, img, cv::NORM_L1) / static_cast<double>(img.total() * img.channels()), 4.0);
        EXPECT_EQ(cv::norm(readColorImage(byCv), cv::imread(byCv, cv::IMREAD_COLOR), cv::NORM_INF), 0.0);
    }
}

// Damage that the container check (sizes, chunk lengths, markers) does not see reaches
// libpng / libjpeg: still one typed error naming the file.
TEST_F(IoTest, CorruptPngAndJpegGiveTypedErrorsNamingTheFile) {
    const cv::Mat img = noiseImage(CV_8UC3, 5);
    ASSERT_TRUE(cv::imwrite((dir / "ok.png").string(), img));
    std::vector<unsigned char> png = bytesOf(dir / "ok.png");
    ASSERT_GT(png.size(), 100u);
    for (size_t i = 60; i < 80; ++i) png[i] ^= 0x5a;  // inside IDAT: bad CRC / bad deflate data
    writeBytes(dir / "corrupt.png", png);
    std::string e = errorOf([&] { readColorImage((dir / "corrupt.png").string()); });
    EXPECT_NE(e.find("corrupt.png"), std::string::npos) << e;
    EXPECT_NE(e.find("PNG"), std::string::npos) << e;
    EXPECT_THROW(readColorImage((dir / "corrupt.png").string()), IoError);
    std::vector<unsigned char> cut = bytesOf(dir / "ok.png");
    cut.resize(cut.size() / 2);
    writeBytes(dir / "cut.png", cut);
    e = errorOf([&] { readImageUnchanged((dir / "cut.png").string()); });
    EXPECT_NE(e.find("cut.png"), std::string::npos) << e;
    EXPECT_THROW(readImageUnchanged((dir / "cut.png").string()), IoError);

    ASSERT_TRUE(cv::imwrite((dir / "ok.jpg").string(), img));
    std::vector<unsigned char> jpg = bytesOf(dir / "ok.jpg");
    size_t sof = 0;
    for (size_t i = 2; i + 10 < jpg.size() && !sof; ++i)
        if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) sof = i;
    ASSERT_GT(sof, 0u);
    jpg[sof + 9] = 7;  // 7 components in a 3-component frame header
    writeBytes(dir / "corrupt.jpg", jpg);
    e = errorOf([&] { readColorImage((dir / "corrupt.jpg").string()); });
    EXPECT_NE(e.find("corrupt.jpg"), std::string::npos) << e;
    EXPECT_NE(e.find("JPEG"), std::string::npos) << e;
    EXPECT_THROW(readColorImage((dir / "corrupt.jpg").string()), IoError);
    std::vector<unsigned char> jcut = bytesOf(dir / "ok.jpg");
    jcut.resize(jcut.size() * 2 / 3);
    writeBytes(dir / "cut.jpg", jcut);
    e = errorOf([&] { readColorImage((dir / "cut.jpg").string()); });
    EXPECT_NE(e.find("cut.jpg"), std::string::npos) << e;
    EXPECT_THROW(readColorImage((dir / "cut.jpg").string()), IoError);
}

// Other formats go through the codec plugin (libwrinkle_cvcodecs.so, OpenCV's imgcodecs).
TEST_F(IoTest, BmpGoesThroughTheCodecPlugin) {
    const cv::Mat img = noiseImage(CV_8UC3, 9);
    ASSERT_TRUE(cv::imwrite((dir / "cv.bmp").string(), img));
    EXPECT_EQ(cv::norm(readColorImage((dir / "cv.bmp").string()), img, cv::NORM_INF), 0.0);
    writeImage((dir / "us.bmp").string(), img);
    EXPECT_EQ(cv::norm(cv::imread((dir / "us.bmp").string(), cv::IMREAD_UNCHANGED), img, cv::NORM_INF), 0.0);
    const std::string plugin = std::string(WRINKLE_BUILD_DIR) + "/libwrinkle/libwrinkle_cvcodecs.so";
    void* h = dlopen(plugin.c_str(), RTLD_NOW | RTLD_NOLOAD);
    EXPECT_NE(h, nullptr) << plugin << " was not loaded";
    if (h) dlclose(h);
    writeText(dir / "bad.bmp", "BM not really a bitmap");
    const std::string e = errorOf([&] { readColorImage((dir / "bad.bmp").string()); });
    EXPECT_NE(e.find("bad.bmp"), std::string::npos) << e;
    EXPECT_THROW(writeImage((dir / "x.unknownext").string(), img), IoError);
    EXPECT_FALSE(fs::exists(dir / "x.unknownext"));
}

TEST_F(IoTest, JsonManifests) {
    nlohmann::json j = {{"name", "set"}, {"n", 3}};
    j["provenance"] = provenance("io_test");
    writeJson((dir / "m.json").string(), j);
    const auto r = readJson((dir / "m.json").string());
    EXPECT_EQ(r["n"], 3);
    EXPECT_NO_THROW(requireKeys(r, {"name", "n"}, "m.json"));
    EXPECT_THROW(requireKeys(r, {"missing"}, "m.json"), InvalidInputError);
    writeText(dir / "bad.json", "{\"a\": [1, 2,");
    EXPECT_NE(errorOf([&] { readJson((dir / "bad.json").string()); }).find("bad.json"), std::string::npos);
}

TEST_F(IoTest, FailedWriteLeavesNoPartialFile) {
    const std::string p = (dir / "out.obj").string();
    EXPECT_THROW(writeAtomically(p,
                                 [](const std::string& tmp) {
                                     std::ofstream(tmp) << "partial";
                                     throw IoError("simulated disk full");
                                 }),
                 IoError);
    EXPECT_FALSE(fs::exists(p));
    EXPECT_TRUE(fs::is_empty(dir));
    EXPECT_THROW(writeMesh((dir / "no_such_dir" / "m.obj").string(), texturedMesh()), IoError);
}

TEST(RealData, LeePerrySmithAndIctMeshCounts) {
    WRINKLE_REQUIRE_DATA("leeperrysmith");
    const FaceMesh lps = readMesh(data + "/leeperrysmith/LeePerrySmith.obj");
    EXPECT_EQ(lps.numVertices(), 8844);
    EXPECT_EQ(lps.numTriangles(), 2 * 8842);  // quads, triangulated
    EXPECT_TRUE(lps.hasUvs());
    if (!fs::is_directory(data + "/ict-facekit")) GTEST_SKIP() << "ict-facekit absent";
    const FaceMesh ict = readMesh(data + "/ict-facekit/generic_neutral_mesh.obj", "cm");
    EXPECT_EQ(ict.numVertices(), 9409);
    EXPECT_EQ(ict.numTriangles(), 2 * 9230);
    EXPECT_TRUE(ict.hasUvs());
}
