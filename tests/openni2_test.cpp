// OpenNI2 for real (issue 20): the .oni record scanner and its repair (no OpenNI2
// needed), then OpenNI2's test device "Dummy" live, recorded and played back
// through the library, and the face-track commands on it. The OpenNI2 suites skip
// with a reason when the build has no OpenNI2 (libopenni2-dev not installed).
// Suites named OpenNI2* run in scripts/sanitize.sh with leak checks off (the
// drivers are dlopen'ed plugins).
#include <gtest/gtest.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "cli_support.hpp"
#include "test_support.hpp"
#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/capture/oni_file.hpp"
#include "wrinkle/capture/oni_recorder.hpp"
#include "wrinkle/error.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

// --- a hand-made .oni: one depth stream of `frames` uncompressed 4x2 frames ---
struct OniBuilder {
    std::string bytes;
    template <typename T>
    void put(T v) {
        bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
    template <typename T>
    void putAt(size_t at, T v) {
        std::memcpy(&bytes[at], &v, sizeof v);
    }
    size_t header(uint32_t type, uint32_t node, uint64_t undo) {
        const size_t at = bytes.size();
        put<uint32_t>(0x0052494E);
        put<uint32_t>(type);
        put<uint32_t>(node);
        put<uint32_t>(0);  // fields size, patched
        put<uint32_t>(0);  // payload size, patched
        put<uint64_t>(undo);
        return at;
    }
    void finish(size_t at, size_t fieldsEnd) {
        putAt<uint32_t>(at + 12, uint32_t(fieldsEnd - at));
        putAt<uint32_t>(at + 16, uint32_t(bytes.size() - fieldsEnd));
    }
};

struct HandMadeOni {
    std::string bytes;
    size_t endRecord = 0;  // offset of the END record
};

HandMadeOni handMadeOni(int frames) {
    OniBuilder b;
    b.bytes = "NI10";
    b.put<uint8_t>(1), b.put<uint8_t>(0), b.put<uint16_t>(1), b.put<uint32_t>(0);
    b.put<uint64_t>(frames * 33000ull), b.put<uint32_t>(1);
    const size_t node = b.header(0x0D, 1, 0);
    b.put<uint32_t>(6);
    b.bytes.append("Depth", 6);
    b.put<uint32_t>(2), b.bytes.append("NONE", 4), b.put<uint32_t>(uint32_t(frames));
    b.put<uint64_t>(0), b.put<uint64_t>(frames * 33000ull);
    const size_t seekPosField = b.bytes.size();
    b.put<uint64_t>(0);  // seek table position, patched
    b.finish(node, b.bytes.size());
    // the properties OpenNI2's recorder writes for a 1 mm depth stream (video mode, pixel format)
    auto property = [&](uint32_t type, const std::string& name, const std::string& data) {
        const size_t r = b.header(type, 1, 0);
        b.put<uint32_t>(uint32_t(name.size() + 1));
        b.bytes.append(name.c_str(), name.size() + 1);
        b.put<uint32_t>(uint32_t(data.size()));
        b.bytes += data;
        b.finish(r, b.bytes.size());
    };
    auto u64 = [](uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); };
    const uint32_t mode[3] = {4, 2, 30};
    property(3, "oniRequiredFrameSize", u64(16));
    property(3, "xnDeviceMaxDepth", u64(10000));
    property(6, "xnMapOutputMode", std::string(reinterpret_cast<const char*>(mode), sizeof mode));
    property(3, "xnPixelFormat", u64(4));
    property(3, "oniPixelFormat", u64(100));
    const size_t ready = b.header(0x09, 1, 0);  // state ready
    b.finish(ready, b.bytes.size());
    const size_t begin = b.header(0x08, 1, 0);         // data begin: frame count, max timestamp
    b.put<uint32_t>(uint32_t(frames)), b.put<uint64_t>(frames * 33000ull);
    b.finish(begin, b.bytes.size());
    std::vector<uint64_t> dataPos;
    uint64_t prev = 0;
    for (int i = 0; i < frames; ++i) {
        const size_t at = b.header(0x0A, 1, prev);
        b.put<uint64_t>(i * 33000ull), b.put<uint32_t>(uint32_t(i + 1));
        const size_t fieldsEnd = b.bytes.size();
        for (int p = 0; p < 8; ++p) b.put<uint16_t>(uint16_t(1000 + i));
        b.finish(at, fieldsEnd);
        dataPos.push_back(at);
        prev = at;
    }
    const size_t removed = b.header(0x07, 1, 24);  // node removed (undo: the node record)
    b.finish(removed, b.bytes.size());
    const size_t seek = b.header(0x0E, 1, 0);
    const size_t seekFields = b.bytes.size();
    for (int e = 0; e <= frames; ++e) {
        b.put<uint64_t>(e == 0 ? 0 : (e - 1) * 33000ull), b.put<uint32_t>(0), b.put<uint64_t>(e == 0 ? 0 : dataPos[e - 1]);
    }
    b.finish(seek, seekFields);
    b.putAt<uint64_t>(seekPosField, seek);
    const size_t end = b.header(0x0B, 0, 0);
    b.finish(end, b.bytes.size());
    return {b.bytes, end};
}

void writeBytes(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

template <typename T>
T at(const std::string& s, size_t pos) {
    T v{};
    std::memcpy(&v, s.data() + pos, sizeof v);
    return v;
}

std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const IoError& e) {
        return e.what();
    }
    return "no IoError";
}

#define WRINKLE_REQUIRE_OPENNI2() \
    if (!openni2Available()) GTEST_SKIP() << "this build has no OpenNI2 backend (install libopenni2-dev, reconfigure)"

// Every frame of a source (at most `limit`).
std::vector<Frame> readAll(FrameSource& s, int limit = 100000) {
    std::vector<Frame> out;
    Frame f;
    while (int(out.size()) < limit && s.next(f)) out.push_back(f);
    return out;
}

std::string csvOf(const fs::path& dir) { return test::readText(dir / "tracking.csv"); }
long long rowsOf(const std::string& csv) {
    return std::max<long long>(0, std::count(csv.begin(), csv.end(), '\n') - 1);
}

}  // namespace

// --- .oni structure (no OpenNI2 needed) -------------------------------------

TEST(OniFile, InspectsAndRepairsAHandMadeRecording) {
    const fs::path d = test::tempDir("oni_hand");
    const HandMadeOni h = handMadeOni(5);
    writeBytes(d / "a.oni", h.bytes);
    const OniFileInfo info = inspectOniFile((d / "a.oni").string());
    ASSERT_EQ(info.streams.size(), 1u);
    EXPECT_EQ(info.streams[0].kind, "depth");
    EXPECT_EQ(info.streams[0].codec, "NONE");
    EXPECT_EQ(info.frames("depth"), 5);
    EXPECT_EQ(info.frames("color"), 0);
    EXPECT_TRUE(info.needsCroppingRepair());

    EXPECT_EQ(addOniCropping((d / "a.oni").string(), (d / "b.oni").string()), 1);
    const OniFileInfo fixed = inspectOniFile((d / "b.oni").string());
    EXPECT_FALSE(fixed.needsCroppingRepair());
    EXPECT_EQ(fixed.frames("depth"), 5);
    // Every stored position still points at the record it named: the node record's
    // seek table, each seek entry's frame, each frame's previous frame (undo).
    const std::string b = test::readText(d / "b.oni");
    const size_t nodeFields = at<uint32_t>(b, 24 + 12);
    const uint64_t seek = at<uint64_t>(b, 24 + nodeFields - 8);
    ASSERT_LT(seek + 28, b.size());
    EXPECT_EQ(at<uint32_t>(b, seek), 0x0052494Eu);
    EXPECT_EQ(at<uint32_t>(b, seek + 4), 0x0Eu);
    const uint32_t seekFields = at<uint32_t>(b, seek + 12);
    uint64_t previous = 0;
    for (int e = 1; e <= 5; ++e) {
        const uint64_t pos = at<uint64_t>(b, seek + seekFields + e * 20 + 12);
        ASSERT_LT(pos + 40, b.size());
        EXPECT_EQ(at<uint32_t>(b, pos + 4), 0x0Au) << "seek entry " << e;
        EXPECT_EQ(at<uint32_t>(b, pos + 28 + 8), uint32_t(e)) << "frame id at seek entry " << e;
        EXPECT_EQ(at<uint64_t>(b, pos + 20), previous) << "undo position of frame " << e;
        EXPECT_EQ(at<uint16_t>(b, pos + at<uint32_t>(b, pos + 12)), uint16_t(1000 + e - 1));  // payload intact
        previous = pos;
    }
    EXPECT_EQ(b.size(), h.bytes.size() + (28 + 4 + 11 + 4 + 12));
    // A repaired file needs no second repair.
    EXPECT_EQ(addOniCropping((d / "b.oni").string(), (d / "c.oni").string()), 0);
    EXPECT_EQ(test::readText(d / "c.oni"), b);
}

TEST(OniFile, TruncatedUnfinishedAndForeignFilesAreClearErrors) {
    const fs::path d = test::tempDir("oni_bad");
    const HandMadeOni h = handMadeOni(3);
    writeBytes(d / "text.oni", "this is not a recording\n");
    std::string e = errorOf([&] { inspectOniFile((d / "text.oni").string()); });
    EXPECT_NE(e.find("text.oni"), std::string::npos) << e;
    EXPECT_NE(e.find("not an OpenNI2 .oni recording"), std::string::npos) << e;
    writeBytes(d / "cut.oni", h.bytes.substr(0, h.bytes.size() / 2));
    e = errorOf([&] { inspectOniFile((d / "cut.oni").string()); });
    EXPECT_NE(e.find("cut.oni"), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;
    EXPECT_NE(e.find(std::to_string(h.bytes.size() / 2)), std::string::npos) << e;  // where the file ends
    writeBytes(d / "unfinished.oni", h.bytes.substr(0, h.endRecord));  // no END record: the recorder was killed
    e = errorOf([&] { inspectOniFile((d / "unfinished.oni").string()); });
    EXPECT_NE(e.find("unfinished"), std::string::npos) << e;
    std::string garbled = h.bytes;
    garbled[24 + 1] = 'X';  // first record's magic
    writeBytes(d / "garbled.oni", garbled);
    e = errorOf([&] { inspectOniFile((d / "garbled.oni").string()); });
    EXPECT_NE(e.find("corrupt"), std::string::npos) << e;
    e = errorOf([&] { inspectOniFile((d / "missing.oni").string()); });
    EXPECT_NE(e.find("missing.oni"), std::string::npos) << e;
    // through the frame source factory too, whether or not OpenNI2 is built in
    if (openni2Available()) {
        e = errorOf([&] { openSource("oni:" + (d / "cut.oni").string()); });
        EXPECT_NE(e.find("truncated"), std::string::npos) << e;
        e = errorOf([&] { openSource("oni:" + (d / "text.oni").string()); });
        EXPECT_NE(e.find("text.oni"), std::string::npos) << e;
    }
}

// --- OpenNI2's Dummy device --------------------------------------------------

TEST(OpenNI2Dummy, LiveFramesAndRepeatedOpenCloseDoNotCrash) {
    WRINKLE_REQUIRE_OPENNI2();
    // Open and close at once (a stop before the driver's stream thread first runs),
    // then read a few frames, three times: the close order used to crash in the driver.
    for (int round = 0; round < 3; ++round) {
        { auto s = openSource("openni2:Dummy"); }
        auto s = openSource("openni2:Dummy");
        EXPECT_EQ(s->size(), -1);
        const std::vector<Frame> frames = readAll(*s, 6);
        ASSERT_EQ(frames.size(), 6u);
        for (size_t i = 0; i < frames.size(); ++i) {
            ASSERT_TRUE(frames[i].ok()) << frames[i].message;
            EXPECT_EQ(frames[i].depth.size(), cv::Size(320, 240));
            EXPECT_EQ(frames[i].intrinsics.width, 320);
            EXPECT_NEAR(frames[i].intrinsics.fx, 525.0 / 2, 1e-9);  // no field of view: Kinect-like default
            if (i > 0) {
                EXPECT_GT(frames[i].timestamp, frames[i - 1].timestamp);
            }
            EXPECT_NEAR(frames[i].depth.at<float>(0, 5), 2.0f, 1e-6);  // the Dummy's 2 m top row
        }
        EXPECT_EQ(s->stats().skipped, 0);
        bool fovNote = false;
        for (const auto& n : s->stats().notes) fovNote = fovNote || n.find("no field of view") != std::string::npos;
        EXPECT_TRUE(fovNote);
    }
}

TEST(OpenNI2Dummy, ADeviceThatStopsDeliveringEndsTheStreamWithAReason) {
    WRINKLE_REQUIRE_OPENNI2();
    // The Dummy delivers every 33 ms; a 30 ms loss limit sees it as gone after the first
    // gap: frames flagged (dropped after 3 ms each), then a clear end.
    OpenNI2Options o;
    o.uri = "Dummy";
    o.waitMilliseconds = 3;
    o.lostAfterMilliseconds = 30;
    auto s = openOpenNI2(o);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<Frame> frames = readAll(*s, 1000);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
    EXPECT_LT(frames.size(), 1000u);
    EXPECT_GE(s->stats().dropped, 1);
    EXPECT_NE(s->stats().endReason.find("no depth frame from Dummy"), std::string::npos) << s->stats().endReason;
    Frame f;
    EXPECT_FALSE(s->next(f));  // stays ended
}

TEST(OpenNI2Dummy, RecordAndPlayBackDeliversTheRecordedFramesBitIdentical) {
    WRINKLE_REQUIRE_OPENNI2();
    const fs::path d = test::tempDir("oni_roundtrip");
    const std::string file = (d / "dummy.oni").string();
    std::vector<Frame> live;
    OniRecordOptions o;
    o.uri = "Dummy";
    o.maxFrames = 60;
    o.onFrame = [&](const Frame& f) {
        Frame c = f;
        c.depth = f.depth.clone();
        live.push_back(c);
    };
    const OniRecordResult r = recordOni(file, o);
    std::printf("%s\n", r.summary().c_str());
    EXPECT_EQ(r.framesSeen, 60);
    ASSERT_EQ(live.size(), 60u);
    // The recorder is stopped right after the 60th frame; a machine too busy to do so
    // within the Dummy's 33 ms frame period would record a 61st.
    EXPECT_GE(r.depthFrames, 60);
    EXPECT_LE(r.depthFrames, 61);
    EXPECT_GE(r.colorFrames, 50);
    EXPECT_EQ(r.depthWidth, 320);
    EXPECT_EQ(r.depthHeight, 240);
    EXPECT_EQ(r.stoppedBy, "frames");
    EXPECT_EQ(test::entriesOf(d), std::vector<std::string>{"dummy.oni"});  // no temporary file left
    EXPECT_FALSE(inspectOniFile(file).needsCroppingRepair());

    auto src = openSource("oni:" + file);
    EXPECT_EQ(src->size(), r.depthFrames);
    const std::vector<Frame> played = readAll(*src);
    ASSERT_EQ(static_cast<long long>(played.size()), r.depthFrames);
    EXPECT_TRUE(src->stats().endReason.empty()) << src->stats().endReason;
    int withRgb = 0;
    for (size_t i = 0; i < played.size(); ++i) {
        const Frame& p = played[i];
        ASSERT_TRUE(p.ok()) << i << ": " << p.message;
        EXPECT_EQ(p.index, static_cast<long long>(i));
        EXPECT_EQ(p.depth.size(), cv::Size(320, 240));
        if (!p.rgb.empty()) {
            ++withRgb;
            EXPECT_EQ(p.rgb.size(), cv::Size(320, 240));
        }
        if (i > 0) {
            EXPECT_GT(p.timestamp, played[i - 1].timestamp) << i;
        }
        if (i >= live.size()) continue;
        // the recorded frame: same depth bits, same time since the first frame, same intrinsics
        EXPECT_EQ(cv::countNonZero(p.depth != live[i].depth), 0) << "frame " << i << " differs from the recorded one";
        EXPECT_NEAR(p.timestamp - played[0].timestamp, live[i].timestamp - live[0].timestamp, 1e-6) << i;
        EXPECT_EQ(p.intrinsics, live[i].intrinsics);
    }
    EXPECT_GE(withRgb, 50);
    // the Dummy's disc moves: consecutive frames differ (the comparison above is not vacuous)
    EXPECT_GT(cv::countNonZero(played[0].depth != played[1].depth), 0);

    // --realtime paces the same frames at the recorded rate (OpenNI2 shares one device
    // per file name, so the first playback is closed before the second)
    src.reset();
    SourceOptions so;
    so.realtime = true;
    auto paced = openSource("oni:" + file, so);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<Frame> again = readAll(*paced, 16);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(again.size(), 16u);
    EXPECT_GE(wall, 0.95 * (again.back().timestamp - again.front().timestamp));
    EXPECT_EQ(cv::countNonZero(again[15].depth != played[15].depth), 0);
}

TEST(OpenNI2Dummy, DepthOnlyRecordingPlaysWithoutColour) {
    WRINKLE_REQUIRE_OPENNI2();
    const fs::path d = test::tempDir("oni_depthonly");
    OniRecordOptions o;
    o.uri = "Dummy";
    o.maxFrames = 8;
    o.color = false;
    const OniRecordResult r = recordOni((d / "depth.oni").string(), o);
    EXPECT_EQ(r.colorFrames, 0);
    auto src = openSource("oni:" + (d / "depth.oni").string());
    const std::vector<Frame> played = readAll(*src);
    ASSERT_EQ(static_cast<long long>(played.size()), r.depthFrames);
    for (const auto& p : played) EXPECT_TRUE(p.ok() && p.rgb.empty());
    EXPECT_EQ(src->stats().noRgb, r.depthFrames);
    bool noted = false;
    for (const auto& n : src->stats().notes) noted = noted || n.find("no colour stream") != std::string::npos;
    EXPECT_TRUE(noted);
}

TEST(OpenNI2Dummy, ARecordingWithoutCroppingIsPlayedFromARepairedCopy) {
    WRINKLE_REQUIRE_OPENNI2();
    // Like OpenNI2's own recorder writes for the Dummy: no cropping property, which makes
    // OpenNI2's player drop every frame. The library plays a repaired temporary copy.
    const fs::path d = test::tempDir("oni_foreign");
    writeBytes(d / "hand.oni", handMadeOni(4).bytes);
    auto src = openSource("oni:" + (d / "hand.oni").string());
    const std::vector<Frame> played = readAll(*src);
    ASSERT_EQ(played.size(), 4u);
    for (size_t i = 0; i < played.size(); ++i) {
        ASSERT_TRUE(played[i].ok()) << played[i].message;
        EXPECT_EQ(played[i].depth.size(), cv::Size(4, 2));
        EXPECT_NEAR(played[i].depth.at<float>(1, 3), (1000 + i) * 1e-3, 1e-6);
        EXPECT_NEAR(played[i].timestamp, i * 0.033, 1e-9);
    }
    bool noted = false;
    for (const auto& n : src->stats().notes) noted = noted || n.find("repaired copy") != std::string::npos;
    EXPECT_TRUE(noted);
    src.reset();  // the copy goes with the source
    const std::string prefix = "wrinkle-oni-" + std::to_string(::getpid()) + "-";
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
        EXPECT_NE(e.path().filename().string().rfind(prefix, 0), 0u) << "left behind: " << e.path();
    EXPECT_EQ(test::entriesOf(d), std::vector<std::string>{"hand.oni"});  // the original is untouched
}

// --- face-track on the Dummy and on its recording ----------------------------

TEST(OpenNI2Cli, RecordThenRunOnTheDeviceAndTheRecordingExitCleanly) {
    WRINKLE_REQUIRE_OPENNI2();
    const fs::path d = test::tempDir("oni_cli");
    const std::string tool = test::toolPath("face-track");
    const std::string oni = (d / "take.oni").string();
    test::ChildResult r = test::runChild({tool, "record", "--source", "openni2:Dummy", "--out", oni, "--frames", "60"}, d, "rec");
    EXPECT_EQ(r.signal, 0) << r.err;
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("face-track: recorded "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(stopped by frames)"), std::string::npos) << r.out;
    const OniFileInfo info = inspectOniFile(oni);
    EXPECT_GE(info.frames("depth"), 60);

    // live: the disc has no face, every frame is flagged and the summary says so
    r = test::runChild({tool, "run", "--rig", "builtin", "--source", "openni2:Dummy", "--frames", "20", "--out",
                        (d / "live").string(), "--no-gltf"},
                       d, "live");
    EXPECT_EQ(r.signal, 0) << r.err;
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("20 frames from openni2:Dummy"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("20 flagged ("), std::string::npos) << r.out;
    EXPECT_EQ(rowsOf(csvOf(d / "live")), 20);
    std::printf("%s", r.out.c_str());

    // the recording: every recorded frame, flagged the same way
    r = test::runChild({tool, "run", "--rig", "builtin", "--source", "oni:" + oni, "--out", (d / "played").string(), "--no-gltf"},
                       d, "played");
    EXPECT_EQ(r.signal, 0) << r.err;
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    const std::string n = std::to_string(info.frames("depth"));
    EXPECT_NE(r.out.find(n + " frames from oni:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(n + " flagged ("), std::string::npos) << r.out;
    EXPECT_EQ(rowsOf(csvOf(d / "played")), info.frames("depth"));

    // a truncated recording: a clear error naming it, nothing written
    {
        const std::string bytes = test::readText(oni);
        writeBytes(d / "cut.oni", bytes.substr(0, bytes.size() / 3));
    }
    r = test::runChild({tool, "run", "--source", "oni:" + (d / "cut.oni").string(), "--out", (d / "cut").string()}, d, "cut");
    EXPECT_EQ(r.signal, 0);
    EXPECT_EQ(r.code, 3) << r.out << r.err;
    EXPECT_NE(r.err.find("cut.oni"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "cut"));
    // record refuses what it cannot record from
    r = test::runChild({tool, "record", "--source", "oni:" + oni, "--out", (d / "x.oni").string()}, d, "badsrc");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_FALSE(fs::exists(d / "x.oni"));
}

TEST(OpenNI2Cli, CtrlCDuringARecordingLeavesAValidFile) {
    WRINKLE_REQUIRE_OPENNI2();
    const fs::path d = test::tempDir("oni_sigint");
    const std::string oni = (d / "take.oni").string();
    test::Child c({test::toolPath("face-track"), "record", "--source", "openni2:Dummy", "--out", oni}, d, "rec");
    ASSERT_TRUE(c.started());
    ASSERT_TRUE(c.waitForOutput("face-track: recording", 30)) << c.stdoutSoFar();
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    c.signal(SIGINT);
    const test::ChildResult r = c.wait();
    EXPECT_EQ(r.signal, 0) << r.err;
    EXPECT_EQ(r.code, 130) << r.out << r.err;
    EXPECT_NE(r.out.find("(stopped by stop request)"), std::string::npos) << r.out;
    const OniFileInfo info = inspectOniFile(oni);  // throws on an unfinished file
    EXPECT_GE(info.frames("depth"), 10);
    auto src = openSource("oni:" + oni);
    EXPECT_EQ(static_cast<long long>(readAll(*src).size()), info.frames("depth"));
    EXPECT_EQ(test::entriesOf(d, {"rec.stdout", "rec.stderr"}), std::vector<std::string>{"take.oni"});
}
