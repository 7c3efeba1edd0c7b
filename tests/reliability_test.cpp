// Reliability (issue 10): results of parallel synthesis jobs equal serial ones;
// writers on a full disk or an unwritable folder fail with an error naming the
// file, leave no temporary file and keep the previous version of the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "bench/synth_skin_cases.hpp"
#include "cli_support.hpp"
#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/synthesize.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

struct SynthJob {
    ExemplarSet set;
    cv::Mat gradient;
    SynthOptions options;
};

SynthJob synthJob(unsigned seed, NnEngine engine) {
    SynthJob j;
    skin::Light light;
    j.set = skin::makeExemplarSet(40, 0.25, 11 + seed, light, 3);
    skin::CaseOptions o;
    o.size = 56;
    o.furrows = 4;
    o.seed = seed;
    j.gradient = gradientFromImage(skin::shade(skin::makeHeight(o), 0.25, light, {0.5, 0.6, 0.8}, 0.8));
    j.options.exemplarGradients = ExemplarGradients::Texture;
    j.options.engine = engine;
    j.options.threads = 2;  // each job is itself multi-threaded
    j.options.seed = seed;
    return j;
}


}  // namespace

TEST(ThreadSafety, TwoSynthesisJobsInParallelEqualSerialResults) {
    const SynthJob a = synthJob(5, NnEngine::PatchMatch), b = synthJob(9, NnEngine::Exact);
    const SynthResult sa = synthesize(a.gradient, {}, a.set, a.options);
    const SynthResult sb = synthesize(b.gradient, {}, b.set, b.options);
    SynthResult pa, pb, pa2;
    {
        std::thread t1([&] { pa = synthesize(a.gradient, {}, a.set, a.options); });
        std::thread t2([&] { pb = synthesize(b.gradient, {}, b.set, b.options); });
        // and a third sharing job a's (const) exemplar set with t1
        std::thread t3([&] { pa2 = synthesize(a.gradient, {}, a.set, a.options); });
        t1.join();
        t2.join();
        t3.join();
    }
    ASSERT_FALSE(sa.height.empty());
    ASSERT_FALSE(sb.height.empty());
    EXPECT_GT(cv::norm(sa.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(sa.height, pa.height, cv::NORM_INF), 0.0);  // bit for bit
    EXPECT_EQ(cv::norm(sb.height, pb.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(sa.height, pa2.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(sa.energy, pa.energy);
    EXPECT_EQ(sb.energy, pb.energy);
    EXPECT_EQ(cv::norm(sa.matchExemplar, pa.matchExemplar, cv::NORM_INF), 0.0);
}

TEST(ThreadSafety, SynthesizerObjectsOnePerThread) {
    const SynthJob a = synthJob(6, NnEngine::PatchMatch);
    Synthesizer serial(a.set, a.options);
    const SynthResult s = serial.run(a.gradient, {});
    SynthResult p1, p2;
    std::thread t1([&] {
        Synthesizer own(a.set, a.options);
        p1 = own.run(a.gradient, {});
    });
    std::thread t2([&] {
        Synthesizer own(a.set, a.options);
        p2 = own.run(a.gradient, {});
    });
    t1.join();
    t2.join();
    EXPECT_EQ(cv::norm(s.height, p1.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(s.height, p2.height, cv::NORM_INF), 0.0);
}

TEST(DiskFull, WritersFailNamingTheFileAndKeepThePreviousVersion) {
    const fs::path root = test::tempDir("diskfull");
    test::TinyFs tiny(root / "tiny", "256k");
    if (!tiny.mounted()) GTEST_SKIP() << tiny.skipReason();
    const fs::path d = tiny.dir();
    const cv::Mat img(64, 64, CV_8UC3, cv::Scalar(10, 120, 200));
    cv::Mat noise(256, 256, CV_32F);
    cv::randu(noise, -1.0, 1.0);  // incompressible: does not fit once the disk is full
    ExrImage exr;
    exr.add("h", noise);
    const FaceMesh m = test::unitQuad();
    cv::Mat bigImg(256, 256, CV_8UC3);
    cv::randu(bigImg, 0, 255);
    FaceMesh big;
    big.vertices = Eigen::MatrixXd::Random(20000, 3);
    big.triangles.resize(6000, 3);
    for (int t = 0; t < 6000; ++t) big.triangles.row(t) << 3 * t, 3 * t + 1, 3 * t + 2;

    struct Case {
        std::string name;
        std::function<void(const std::string&)> small, large;
    };
    const std::vector<Case> cases = {
        {"r.json", [&](const std::string& p) { writeJson(p, {{"v", 1}}); },
         [&](const std::string& p) { writeJson(p, nlohmann::json(std::vector<double>(100000, 0.123456789))); }},
        {"i.png", [&](const std::string& p) { writeImage(p, img); }, [&](const std::string& p) { writeImage(p, bigImg); }},
        {"h.exr", [&](const std::string& p) {
             ExrImage e;
             e.add("h", cv::Mat(4, 4, CV_32F, cv::Scalar(1)));
             writeExr(p, e);
         },
         [&](const std::string& p) { writeExr(p, exr); }},
        {"m.obj", [&](const std::string& p) { writeMesh(p, m); }, [&](const std::string& p) { writeMesh(p, big); }},
        {"m.ply", [&](const std::string& p) { writeMesh(p, m); }, [&](const std::string& p) { writeMesh(p, big); }},
    };
    for (const auto& c : cases) c.small((d / c.name).string());  // earlier results
    std::map<std::string, std::string> before;
    for (const auto& c : cases) before[c.name] = test::readText(d / c.name);
    tiny.fill();
    for (const auto& c : cases) {
        const std::string path = (d / c.name).string();
        try {
            c.large(path);
            ADD_FAILURE() << c.name << ": writing to a full disk did not fail";
        } catch (const IoError& e) {
            const std::string msg = e.what();
            std::printf("%s: %s\n", c.name.c_str(), msg.c_str());
            EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;  // names the file (not its temporary name)
            EXPECT_EQ(msg.find(".tmp"), std::string::npos) << msg;
        }
        EXPECT_EQ(test::readText(d / c.name), before[c.name]) << c.name << ": the previous version was damaged";
    }
    std::vector<std::string> keep{"filler"};
    for (const auto& c : cases) keep.push_back(c.name);
    EXPECT_TRUE(test::entriesOf(d, keep).empty()) << "temporary files left: " << test::entriesOf(d, keep).front();
}

TEST(DiskFull, UnwritableFoldersAreClearErrors) {
    const fs::path root = test::tempDir("unwritable");
    { std::ofstream os(root / "afile"); os << "x"; }
    const std::string underFile = (root / "afile" / "out.json").string();
    try {
        writeJson(underFile, {{"v", 1}});
        ADD_FAILURE() << "no error";
    } catch (const IoError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(underFile + ": ", 0), 0u) << e.what();
    }
    // checkWritableFolder: parent is a file, a pseudo file system, a good nested folder (left as it was)
    EXPECT_THROW(checkWritableFolder((root / "afile" / "out").string()), IoError);
    try {
        checkWritableFolder("/proc/wrinkle_test_out");
        ADD_FAILURE() << "/proc accepted";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("/proc/wrinkle_test_out"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists("/proc/wrinkle_test_out"));
    EXPECT_NO_THROW(checkWritableFolder((root / "new" / "nested").string()));
    EXPECT_FALSE(fs::exists(root / "new"));  // the probe removes the folders it made
    EXPECT_NO_THROW(checkWritableFolder(root.string()));
    EXPECT_EQ(test::entriesOf(root), std::vector<std::string>{"afile"});
    // a full disk is found by the probe too
    test::TinyFs tiny(root / "tiny", "64k");
    if (!tiny.mounted()) GTEST_SKIP() << tiny.skipReason();
    tiny.fill();
    EXPECT_THROW(checkWritableFolder((tiny.dir() / "out").string()), IoError);
    EXPECT_EQ(test::entriesOf(tiny.dir()), std::vector<std::string>{"filler"});
}

TEST(Interrupt, FaceTrackStopsAtTheNextFrameAndKeepsTheFramesTracked) {
    const fs::path root = test::tempDir("facetrack_interrupt");
    FaceLabOptions fo;
    fo.columns = 61;
    fo.rows = 51;
    const Rig rig = builtinFace(fo);
    TrajectoryOptions to;
    to.frames = 1;
    const fs::path tum = root / "tum";
    CaptureOptions co;
    writeTumSequence(tum.string(), rig, makeTrajectory(rig, to), co);
    // the one rendered frame 3000 times (100 s of capture): far longer than the test waits
    std::string depthLine, rgbLine;
    {
        std::istringstream d(test::readText(tum / "depth.txt")), r(test::readText(tum / "rgb.txt"));
        for (std::string l; std::getline(d, l);)
            if (!l.empty() && l[0] != '#') depthLine = l.substr(l.find(' ') + 1);
        for (std::string l; std::getline(r, l);)
            if (!l.empty() && l[0] != '#') rgbLine = l.substr(l.find(' ') + 1);
    }
    ASSERT_FALSE(depthLine.empty());
    {
        std::ofstream d(tum / "depth.txt"), r(tum / "rgb.txt");
        for (int i = 0; i < 3000; ++i) {
            d << 1.0 + i / 30.0 << " " << depthLine << "\n";
            r << 1.0 + i / 30.0 << " " << rgbLine << "\n";
        }
    }
    const fs::path out = root / "out";
    test::Child c({test::toolPath("face-track"), "run", "--source", "tum:" + tum.string(), "--out", out.string(), "--no-gltf"},
                  root, "track");
    ASSERT_TRUE(c.started());
    ASSERT_TRUE(c.waitForOutput("face-track: tracking", 120)) << c.stdoutSoFar();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    c.signal(SIGTERM);
    const test::ChildResult r = c.wait();
    std::printf("%s%s", r.out.c_str(), r.err.c_str());
    EXPECT_EQ(r.code, 130) << r.out << r.err;
    const std::string csv = test::readText(out / "tracking.csv");
    std::istringstream is(csv);
    std::string header, line;
    std::getline(is, header);
    const auto commas = std::count(header.begin(), header.end(), ',');
    int rows = 0;
    while (std::getline(is, line)) {
        ++rows;
        EXPECT_EQ(std::count(line.begin(), line.end(), ','), commas) << "row " << rows << ": " << line;
    }
    EXPECT_GT(rows, 0);
    EXPECT_LT(rows, 3000);
    EXPECT_NE(r.out.find("face-track: " + std::to_string(rows) + " frames"), std::string::npos) << r.out;
    EXPECT_EQ(test::entriesOf(out), std::vector<std::string>{"tracking.csv"});  // no temporary file
}

TEST(ImageContainer, TruncatedFilesFailBeforeDecodingAndGoodOnesPass) {
    const fs::path d = test::tempDir("image_container");
    cv::Mat img(40, 50, CV_8UC3);
    cv::randu(img, 0, 255);
    for (const char* ext : {".png", ".jpg"}) {
        const fs::path p = d / (std::string("a") + ext);
        writeImage(p.string(), img);
        EXPECT_EQ(readColorImage(p.string()).size(), img.size()) << ext;
        const std::string bytes = test::readText(p);
        // data after the end (some cameras append to JPEGs) is accepted
        { std::ofstream os(d / (std::string("trailing") + ext), std::ios::binary); os << bytes << "TRAILING-DATA"; }
        EXPECT_EQ(readColorImage((d / (std::string("trailing") + ext)).string()).size(), img.size()) << ext;
        // cut short: refused by the container check, naming the file
        const fs::path cut = d / (std::string("cut") + ext);
        { std::ofstream os(cut, std::ios::binary); os << bytes.substr(0, bytes.size() - 20); }
        try {
            readColorImage(cut.string());
            ADD_FAILURE() << ext << ": a truncated file was decoded";
        } catch (const IoError& e) {
            EXPECT_EQ(std::string(e.what()).rfind(cut.string() + ": truncated", 0), 0u) << e.what();
        }
    }
    // the depth reader uses the same check
    writeDepthPng((d / "depth.png").string(), cv::Mat(8, 8, CV_32F, cv::Scalar(1.0f)), 0.2);
    const std::string depth = test::readText(d / "depth.png");
    { std::ofstream os(d / "depth_cut.png", std::ios::binary); os << depth.substr(0, depth.size() - 20); }
    EXPECT_NO_THROW(readDepthPng((d / "depth.png").string(), 0.2));
    EXPECT_THROW(readDepthPng((d / "depth_cut.png").string(), 0.2), IoError);
    fs::remove_all(d);
}

TEST(ImageContainer, ExrAttributeLargerThanTheFileIsRefusedBeforeAllocating) {
    // fuzz_exr slow unit: a 417-byte file whose attribute claimed 1.9 GB, which OpenEXR
    // allocated (10 s under ASan) before noticing the end of the file
    const fs::path d = test::tempDir("exr_header");
    std::string bytes("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);
    bytes += std::string("channels\0chlist\0", 16) + std::string("\x00\x00\x69\x73", 4) + std::string(64, 'x');
    { std::ofstream os(d / "big_attr.exr", std::ios::binary); os << bytes; }
    try {
        readExr((d / "big_attr.exr").string());
        ADD_FAILURE() << "accepted";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("attribute 'channels' claims"), std::string::npos) << e.what();
    }
    // a good file passes the header walk
    ExrImage e;
    e.add("h", cv::Mat(5, 7, CV_32F, cv::Scalar(0.5f)));
    writeExr((d / "ok.exr").string(), e);
    EXPECT_EQ(readExr((d / "ok.exr").string()).width(), 7);
    fs::remove_all(d);
}

TEST(Resume, CompletionMarkerAndStaleStagingFolders) {
    const fs::path d = test::tempDir("resume_marker");
    WrinkleSynthInput in;
    in.name = "photo.png";
    in.image = cv::Mat(6, 8, CV_8UC3, cv::Scalar(100, 110, 120));
    in.mesh = test::unitQuad();
    in.mapping = ImageMapping::throughUv();
    WrinkleSynthResult r;
    r.displace.mesh = test::unitQuad();
    r.heightMm = cv::Mat::zeros(6, 8, CV_32F);
    // a stage left by a process that is gone (killed mid-save) and one of a live process (pid 1)
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    ASSERT_GT(child, 0);
    int status = 0;
    ::waitpid(child, &status, 0);
    const fs::path out = d / "out";
    const fs::path dead = out / (".staging-" + std::to_string(child) + "-0"), live = out / ".staging-1-0";
    fs::create_directories(dead);
    fs::create_directories(live);
    { std::ofstream os(dead / "wrinkled.obj"); os << "partial"; }
    EXPECT_FALSE(wrinkleSynthOutputsComplete(out.string()));
    const auto names = saveWrinkleSynthOutputs(r, in, out.string());
    EXPECT_EQ(names.back(), "report.json");  // moved in last: the completion marker
    EXPECT_FALSE(fs::exists(dead));
    EXPECT_TRUE(fs::exists(live));
    EXPECT_TRUE(wrinkleSynthOutputsComplete(out.string()));
    EXPECT_TRUE(wrinkleSynthOutputsComplete(out.string(), "photo.png"));
    EXPECT_FALSE(wrinkleSynthOutputsComplete(out.string(), "other.png"));  // another job's folder
    { std::ofstream os(out / "report.json"); os << "{\"input\": \"photo.png\""; }  // cut short
    EXPECT_FALSE(wrinkleSynthOutputsComplete(out.string(), "photo.png"));
    fs::remove(out / "report.json");
    EXPECT_FALSE(wrinkleSynthOutputsComplete(out.string()));
    fs::remove_all(d);
}

TEST(Resume, ARerunRemovesOptionalOutputsItDoesNotWrite) {
    // An earlier run with a face fit and UVs left fitted.obj and the wrinkle map; this one
    // (a given mesh without known units) writes neither: they must not stay beside its report.
    const fs::path out = test::tempDir("rerun_optional") / "out";
    fs::create_directories(out);
    for (const char* n : {"fitted.obj", "wrinkle_map.exr", "wrinkle_map_normal.png"}) std::ofstream(out / n) << "old";
    { std::ofstream os(out / "notes.txt"); os << "the user's own file"; }
    WrinkleSynthInput in;
    in.name = "photo.png";
    in.image = cv::Mat(6, 8, CV_8UC3, cv::Scalar(100, 110, 120));
    in.mesh = test::unitQuad();
    in.mapping = ImageMapping::throughUv();
    WrinkleSynthResult r;
    r.displace.mesh = test::unitQuad();
    r.heightMm = cv::Mat::zeros(6, 8, CV_32F);
    const auto names = saveWrinkleSynthOutputs(r, in, out.string());
    for (const char* n : {"fitted.obj", "wrinkle_map.exr", "wrinkle_map_normal.png"}) {
        EXPECT_EQ(std::count(names.begin(), names.end(), n), 0) << n;
        EXPECT_FALSE(fs::exists(out / n)) << n;
    }
    EXPECT_TRUE(fs::exists(out / "notes.txt"));  // files that are not outputs stay
    EXPECT_TRUE(wrinkleSynthOutputsComplete(out.string(), "photo.png"));
    fs::remove_all(out.parent_path());
}

TEST(ImageContainer, ExrChannelListOverrunningItsSizeIsRefused) {
    // fuzz_exr timeout unit (377 bytes): the channel list holds more entries than its
    // size says; OpenEXR follows the entries, lands on garbage and allocates 2 GB
    const std::string hex =
        "762f3101020000006368616e6e656c730063686c697374003900000067780002000000000000000001000001000000677900"
        "0200000000000001000000010000006800020000000000000100000001000000680002000000000000000100000001000000"
        "00636f6d7273657369706f6e00636f6d7072657373696f6e0001000000006461746157696e646f7700626f78326900100000"
        "0000000000000000000200000001000000646973706c617957696e646f7700626f7832690010000000000000000000000002"
        "000000010000006c696e654f72646572006c696e654f762f3101020000006368616e6e656c730063686c69d1d1d1d1d1d1d1"
        "d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1"
        "d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d1d17374003900"
        "0000677800020000000072646572000100000000706978656c4173";
    std::string bytes;
    for (size_t i = 0; i + 1 < hex.size(); i += 2) bytes.push_back(char(std::stoi(hex.substr(i, 2), nullptr, 16)));
    const fs::path d = test::tempDir("exr_chlist");
    { std::ofstream os(d / "unit.exr", std::ios::binary); os << bytes; }
    const auto t0 = std::chrono::steady_clock::now();
    try {
        readExr((d / "unit.exr").string());
        ADD_FAILURE() << "accepted";
    } catch (const IoError& e) {  // refused by the header walk, before OpenEXR allocates
        EXPECT_NE(std::string(e.what()).find("corrupt EXR header"), std::string::npos) << e.what();
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
    fs::remove_all(d);
}
