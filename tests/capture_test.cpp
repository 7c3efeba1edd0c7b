// Frame sources (TUM folders with missing/unmatched/corrupt frames, image
// sequences, the factory, OpenNI2 "no device"), depth -> points, temporal
// filter, face crop.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "synthetic_depth.hpp"
#include "test_support.hpp"
#include "wrinkle/capture/depth_points.hpp"
#include "wrinkle/capture/face_crop.hpp"
#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/capture/temporal_filter.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

cv::Mat depth16(int w, int h, double metres, double perMetre) {
    return cv::Mat(h, w, CV_16U, cv::Scalar(static_cast<int>(metres * perMetre)));
}

// A TUM folder: depth at 30 Hz, rgb offset by 5 ms; depth 3 missing on disk, depth 5 corrupt,
// rgb for depth 7 absent from rgb.txt (unmatched), rgb 8 of the wrong size.
fs::path makeTum() {
    const fs::path d = test::tempDir("tum");
    fs::create_directories(d / "rgb");
    fs::create_directories(d / "depth");
    std::ofstream rgbTxt(d / "rgb.txt"), depthTxt(d / "depth.txt");
    rgbTxt << "# color images\n# file: 'x'\n# timestamp filename\n";
    depthTxt << "# depth maps\n";
    for (int i = 0; i < 10; ++i) {
        const double t = 100.0 + i / 30.0;
        char dn[64], rn[64];
        std::snprintf(dn, sizeof dn, "depth/%.6f.png", t);
        std::snprintf(rn, sizeof rn, "rgb/%.6f.png", t + 0.005);
        depthTxt << std::fixed << t << " " << dn << "\n";
        if (i != 7) rgbTxt << std::fixed << t + 0.005 << " " << rn << "\n";
        if (i != 3 && i != 5) cv::imwrite((d / dn).string(), depth16(32, 24, 0.5 + 0.1 * i, 5000));
        if (i == 5) std::ofstream(d / dn) << "not a png";
        cv::imwrite((d / rn).string(), cv::Mat(i == 8 ? 12 : 24, i == 8 ? 16 : 32, CV_8UC3, cv::Scalar(10, 20, 30)));
    }
    Intrinsics k;
    k.width = 32, k.height = 24, k.fx = k.fy = 30, k.cx = 15.5, k.cy = 11.5;
    std::ofstream(d / "intrinsics.json") << toJson(k).dump();
    return d;
}

}  // namespace

TEST(TumSource, AssociatesAndReportsBadFrames) {
    const fs::path d = makeTum();
    auto src = openSource("tum:" + d.string());
    EXPECT_EQ(src->size(), 10);
    std::vector<Frame> frames;
    Frame f;
    while (src->next(f)) frames.push_back(f);
    ASSERT_EQ(frames.size(), 10u);
    EXPECT_TRUE(frames[0].ok());
    EXPECT_EQ(frames[0].rgb.size(), cv::Size(32, 24));
    EXPECT_NEAR(frames[2].depth.at<float>(5, 5), 0.7, 1e-4);  // 5000 per metre
    EXPECT_NEAR(frames[2].timestamp, 100.0 + 2 / 30.0, 1e-6);
    EXPECT_EQ(frames[2].intrinsics.fx, 30);                    // from intrinsics.json
    EXPECT_EQ(frames[3].status, FrameStatus::kDropped);
    EXPECT_NE(frames[3].message.find("missing"), std::string::npos);
    EXPECT_EQ(frames[5].status, FrameStatus::kCorrupt);
    EXPECT_TRUE(frames[7].ok());  // depth only: its rgb is not listed
    EXPECT_TRUE(frames[7].rgb.empty());
    EXPECT_EQ(frames[8].status, FrameStatus::kCorrupt);  // rgb/depth size mismatch
    EXPECT_NE(frames[8].message.find("sizes differ"), std::string::npos);
    const SourceStats& s = src->stats();
    EXPECT_EQ(s.delivered, 10);
    EXPECT_EQ(s.dropped, 1);
    EXPECT_EQ(s.corrupt, 2);
    EXPECT_EQ(s.unmatched, 1);
    EXPECT_EQ(s.noRgb, 1);
    EXPECT_EQ(s.problems.size(), 3u);
}

TEST(TumSource, ToleranceAndRequireRgb) {
    const fs::path d = makeTum();
    TumOptions o;
    o.maxTimeDifference = 0.001;  // rgb is 5 ms off: nothing matches
    o.requireRgb = true;
    auto src = openTumFolder(d.string(), o);
    Frame f;
    int dropped = 0;
    while (src->next(f)) dropped += f.status == FrameStatus::kDropped;
    EXPECT_EQ(dropped, 10);
    EXPECT_EQ(src->stats().unmatched, 10);
}

TEST(TumSource, OneToOneClosestPairs) {
    // Two depth frames compete for one rgb frame: the closer one gets it.
    const fs::path d = test::tempDir("tum_pairs");
    fs::create_directories(d / "depth");
    fs::create_directories(d / "rgb");
    std::ofstream(d / "depth.txt") << "1.000 depth/a.png\n1.010 depth/b.png\n";
    std::ofstream(d / "rgb.txt") << "1.008 rgb/a.png\n";
    cv::imwrite((d / "depth/a.png").string(), depth16(640, 480, 1.0, 5000));
    cv::imwrite((d / "depth/b.png").string(), depth16(640, 480, 1.0, 5000));
    cv::imwrite((d / "rgb/a.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)));
    auto src = openTumFolder(d.string());
    Frame a, b;
    ASSERT_TRUE(src->next(a));
    ASSERT_TRUE(src->next(b));
    EXPECT_TRUE(a.rgb.empty());
    EXPECT_FALSE(b.rgb.empty());
    EXPECT_FALSE(src->next(a));
}

TEST(TumSource, BadFoldersThrowClearErrors) {
    EXPECT_THROW(openSource("tum:/nonexistent/folder"), IoError);
    const fs::path d = test::tempDir("tum_bad");
    EXPECT_THROW(openTumFolder(d.string()), IoError);  // no depth.txt
    std::ofstream(d / "depth.txt") << "garbage line without timestamp\n";
    try {
        openTumFolder(d.string());
        FAIL();
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("line 1"), std::string::npos);
    }
    EXPECT_THROW(openSource("bogus:x"), InvalidInputError);
    EXPECT_THROW(openSource(""), InvalidInputError);
}

// Regression (scripts/fuzz.sh fuzz_tum): a file name longer than NAME_MAX in
// depth.txt made std::filesystem::exists throw filesystem_error, which escaped
// the reader as std::terminate. The frame must come back as a dropped frame.
TEST(TumSource, OverlongFileNameIsAMissingFrame) {
    const fs::path d = test::tempDir("tum_longname");
    const std::string longName = "depth/" + std::string(300, 'x') + ".png";
    std::ofstream(d / "depth.txt") << "# depth\n0.0 " << longName << "\n";
    std::ofstream(d / "rgb.txt") << "# rgb\n0.0 rgb/" << std::string(300, 'y') << ".png\n";
    auto src = openTumFolder(d.string());
    Frame f;
    ASSERT_TRUE(src->next(f));
    EXPECT_EQ(f.status, FrameStatus::kDropped);
    EXPECT_NE(f.message.find("missing"), std::string::npos) << f.message;
    EXPECT_NE(f.message.find(std::string(300, 'x')), std::string::npos);  // names the file
    EXPECT_FALSE(src->next(f));
}

// Issue 19/20: depth images of another size than intrinsics.json.
TEST(TumSource, DepthOfAnotherSizeThanTheIntrinsicsIsScaledWithANoteOrAClearError) {
    const fs::path d = test::tempDir("tum_sizes");
    fs::create_directories(d / "rgb");
    fs::create_directories(d / "depth");
    std::ofstream(d / "depth.txt") << "1.0 depth/a.png\n1.1 depth/b.png\n1.2 depth/c.png\n";
    std::ofstream(d / "rgb.txt") << "1.0 rgb/a.png\n1.1 rgb/b.png\n1.2 rgb/c.png\n";
    cv::imwrite((d / "depth/a.png").string(), depth16(16, 12, 0.8, 5000));  // half of 32x24
    cv::imwrite((d / "rgb/a.png").string(), cv::Mat(12, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
    cv::imwrite((d / "depth/b.png").string(), depth16(16, 12, 0.8, 5000));  // rgb still 32x24
    cv::imwrite((d / "rgb/b.png").string(), cv::Mat(24, 32, CV_8UC3, cv::Scalar(1, 2, 3)));
    cv::imwrite((d / "depth/c.png").string(), depth16(20, 12, 0.8, 5000));  // another aspect ratio
    cv::imwrite((d / "rgb/c.png").string(), cv::Mat(12, 20, CV_8UC3, cv::Scalar(1, 2, 3)));
    Intrinsics k;
    k.width = 32, k.height = 24, k.fx = k.fy = 30, k.cx = 15.5, k.cy = 11.5;
    std::ofstream(d / "intrinsics.json") << toJson(k).dump();
    auto src = openSource("tum:" + d.string());
    Frame a, b, c;
    ASSERT_TRUE(src->next(a) && src->next(b) && src->next(c));
    ASSERT_TRUE(a.ok()) << a.message;
    EXPECT_EQ(a.intrinsics, k.scaled(0.5));
    EXPECT_EQ(a.intrinsics.width, 16);
    ASSERT_EQ(src->stats().notes.size(), 1u);
    const std::string note = src->stats().notes[0];
    for (const char* part : {"depth/a.png", "16x12", "intrinsics.json", "32x24", "scaled by 0.5"})
        EXPECT_NE(note.find(part), std::string::npos) << part << " missing in: " << note;
    EXPECT_EQ(b.status, FrameStatus::kCorrupt);
    for (const char* part : {"rgb/b.png", "32x24", "depth/b.png", "16x12"})
        EXPECT_NE(b.message.find(part), std::string::npos) << part << " missing in: " << b.message;
    EXPECT_EQ(c.status, FrameStatus::kCorrupt);
    for (const char* part : {"depth/c.png", "20x12", "intrinsics.json", "32x24", "aspect ratio"})
        EXPECT_NE(c.message.find(part), std::string::npos) << part << " missing in: " << c.message;
}

TEST(ImageSequence, ReadsNumberedFilesWithGaps) {
    const fs::path d = test::tempDir("imgseq");
    fs::create_directories(d / "depth");
    for (int i : {0, 1, 3}) {
        char n[64];
        std::snprintf(n, sizeof n, "depth/%06d.png", i);
        cv::imwrite((d / n).string(), depth16(640, 480, 0.8, 1000));
    }
    auto src = openSource("images:" + d.string());
    EXPECT_EQ(src->size(), 4);
    Frame f;
    std::vector<FrameStatus> st;
    while (src->next(f)) st.push_back(f.status);
    ASSERT_EQ(st.size(), 4u);
    EXPECT_EQ(st[2], FrameStatus::kDropped);
    EXPECT_EQ(st[3], FrameStatus::kOk);
}

TEST(Registry, CustomSchemes) {
    struct One : FrameSource {
        bool done = false;
        bool next(Frame& f) override {
            if (done) return false;
            done = true;
            f = Frame{};
            f.depth = cv::Mat(480, 640, CV_32F, cv::Scalar(1.0f));
            count(f);
            return true;
        }
        std::string describe() const override { return "one"; }
    };
    registerSourceScheme("one", [](const std::string&) { return std::make_unique<One>(); });
    auto s = openSource("one:");
    Frame f;
    EXPECT_TRUE(s->next(f));
    EXPECT_FALSE(s->next(f));
}

TEST(OpenNI2, NoDeviceIsACleanError) {
    EXPECT_EQ(openni2Available(), WRINKLE_HAVE_OPENNI2 == 1);
    try {
        auto s = openSource("openni2");
        // A machine with a sensor (or a dummy device) opens: it must then deliver frames.
        Frame f;
        EXPECT_TRUE(s->next(f));
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("no device"), std::string::npos) << e.what();
    } catch (const InvalidInputError& e) {
        EXPECT_FALSE(openni2Available()) << e.what();
    }
    EXPECT_THROW(openSource("oni:/nonexistent.oni"), IoError);
    if (openni2Available()) {
        const fs::path d = test::tempDir("oni");
        std::ofstream(d / "bad.oni") << "this is not a recording";
        EXPECT_THROW(openSource("oni:" + (d / "bad.oni").string()), IoError);
    }
}

TEST(DepthPoints, PlaneNormalsAndInvalidPixels) {
    const Intrinsics k = Intrinsics::kinect();
    test::AnalyticScene plane;
    plane.planeNormal = Eigen::Vector3d(0.3, 0, -1).normalized();
    plane.planeOffset = -0.8 * std::abs(plane.planeNormal.z());
    cv::Mat d = plane.render(k);
    d(cv::Rect(100, 100, 20, 20)).setTo(0);
    const PointCloud c = depthToPoints(d, k);
    EXPECT_EQ(c.size(), 640 * 480 - 20 * 20);  // holes have one-sided normals, only hole pixels vanish
    double worst = 0;
    for (int i = 0; i < c.size(); ++i) {
        worst = std::max(worst, (c.normals.row(i).transpose() - plane.planeNormal).norm());
        EXPECT_NEAR(plane.planeNormal.dot(c.points.row(i).transpose()), plane.planeOffset, 1e-5);
    }
    EXPECT_LT(worst, 1e-3);
    EXPECT_THROW(depthToPoints(d, Intrinsics::kinect().scaled(0.5)), InvalidInputError);
    const cv::Mat half = downsampleDepth(d);
    EXPECT_EQ(half.size(), cv::Size(320, 240));
    EXPECT_EQ(half.at<float>(55, 55), 0.0f);  // fully inside the hole
}

namespace {
// The filter's rule pixel by pixel (without fillHoles): the decay-weighted mean of the samples
// within the gate of the newest one; 0 where the newest is invalid (0, NaN, Inf).
float referenceSmoothed(const std::vector<cv::Mat>& newestFirst, int y, int x, double decay, double gate) {
    const float z0 = newestFirst[0].at<float>(y, x);
    float sw = 0, sz = 0;
    for (size_t a = 0; a < newestFirst.size(); ++a) {
        const float z = newestFirst[a].at<float>(y, x), w = static_cast<float>(std::pow(decay, static_cast<double>(a)));
        if (z > 0 && std::abs(z - z0) <= static_cast<float>(gate)) sw += w, sz += w * z;
    }
    return z0 > 0 && sw > 0 ? sz / sw : 0.f;
}
}  // namespace

// The row-wise (SSE2) smoothing gives the per-pixel rule's result bit for bit, at every width
// (vector body and scalar tail) and with holes, NaN, Inf and motion; pushCropped's region as well.
TEST(TemporalFilter, RowWiseSmoothingEqualsThePerPixelRule) {
    TemporalFilterOptions o;  // decay 0.3, gate 4 mm, k = 5
    TemporalDepthFilter full(o), cropped(o);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<cv::Mat> history;  // newest first
    const cv::Rect roi(3, 2, 23, 9);   // odd width: a scalar tail after the 4-wide body
    for (int f = 0; f < 7; ++f) {
        cv::Mat d(15, 31, CV_32F);
        for (int y = 0; y < d.rows; ++y)
            for (int x = 0; x < d.cols; ++x) {
                const float r = u(rng);
                d.at<float>(y, x) = r < 0.08f ? 0.0f : r < 0.1f ? std::numeric_limits<float>::quiet_NaN()
                                  : r < 0.12f ? std::numeric_limits<float>::infinity()
                                              : 0.7f + 0.006f * u(rng);  // some samples beyond the 4 mm gate
            }
        history.insert(history.begin(), d.clone());
        if (history.size() > 5) history.pop_back();
        const cv::Mat a = full.push(d), b = cropped.pushCropped(d, roi);
        ASSERT_EQ(b.size(), roi.size());
        if (f == 0) continue;  // one frame: returned as it came
        for (int y = 0; y < d.rows; ++y)
            for (int x = 0; x < d.cols; ++x) {
                const float want = referenceSmoothed(history, y, x, o.decay, o.maxDeviation);
                ASSERT_EQ(std::memcmp(&want, &a.at<float>(y, x), sizeof(float)), 0) << "frame " << f << " at " << x << "," << y;
                if (roi.contains(cv::Point(x, y))) {
                    ASSERT_EQ(std::memcmp(&want, &b.at<float>(y - roi.y, x - roi.x), sizeof(float)), 0);
                }
            }
    }
}

// pushCropped with a region that moves by more than the kept margin between frames: rows that lie
// in every age's kept region go through the one-pass row (all ages at once), the others age by
// age; both give the per-pixel rule over the ages that kept the pixel, bit for bit.
TEST(TemporalFilter, MovingCroppedRegionEqualsThePerPixelRuleOverTheKeptAges) {
    TemporalFilterOptions o;  // decay 0.3, gate 4 mm, k = 5
    TemporalDepthFilter filt(o);
    const int m = TemporalDepthFilter::kCroppedKeepMarginPx;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    struct Past {
        cv::Mat depth;
        cv::Rect kept;
    };
    std::vector<Past> history;  // newest first
    const cv::Rect all(0, 0, 3 * m + 61, 2 * m + 37);
    for (int f = 0; f < 9; ++f) {
        cv::Mat d(all.size(), CV_32F);
        for (int y = 0; y < d.rows; ++y)
            for (int x = 0; x < d.cols; ++x) {
                const float r = u(rng);
                d.at<float>(y, x) = r < 0.08f ? 0.0f : r < 0.1f ? std::numeric_limits<float>::quiet_NaN()
                                                              : 0.7f + 0.006f * u(rng);
            }
        // Steps of up to m + 29 px right and m / 2 down and back: some rows and columns of the
        // region lie outside older frames' kept regions.
        const cv::Rect roi((f * (m + 29)) % (all.width - 29), (f % 3) * (m / 2), 29, 21 + f % 2);
        history.insert(history.begin(), {d.clone(), cv::Rect(roi.x - m, roi.y - m, roi.width + 2 * m, roi.height + 2 * m) & all});
        if (history.size() > 5) history.pop_back();
        const cv::Mat b = filt.pushCropped(d, roi);
        ASSERT_EQ(b.size(), roi.size());
        if (f == 0) continue;  // one frame: returned as it came
        for (int y = roi.y; y < roi.y + roi.height; ++y)
            for (int x = roi.x; x < roi.x + roi.width; ++x) {
                const float z0 = history[0].depth.at<float>(y, x);
                float sw = 0, sz = 0;
                for (size_t a = 0; a < history.size(); ++a) {
                    if (!history[a].kept.contains(cv::Point(x, y))) continue;
                    const float z = history[a].depth.at<float>(y, x), w = static_cast<float>(std::pow(o.decay, double(a)));
                    if (z > 0 && std::abs(z - z0) <= static_cast<float>(o.maxDeviation)) sw += w, sz += w * z;
                }
                const float want = z0 > 0 && sw > 0 ? sz / sw : 0.f;
                const float got = b.at<float>(y - roi.y, x - roi.x);
                ASSERT_EQ(std::memcmp(&want, &got, sizeof(float)), 0) << "frame " << f << " at " << x << "," << y << ": " << want << " vs " << got;
            }
    }
}

// downsampleDepth's four-wide body gives the scalar rule's result bit for bit (the mean of the
// valid samples of each 2x2 block within maxDepthJump of their minimum; 0 without any), at every
// width and height (odd ones: partial blocks), with holes, NaN, Inf and depth jumps.
TEST(DownsampleDepth, VectorBodyEqualsThePerBlockRule) {
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const float jump = 0.02f;
    for (int cols = 1; cols <= 21; ++cols)
        for (int rows : {1, 2, 5, 8}) {
            cv::Mat d(rows, cols, CV_32F);
            for (int y = 0; y < rows; ++y)
                for (int x = 0; x < cols; ++x) {
                    const float r = u(rng);
                    d.at<float>(y, x) = r < 0.15f ? 0.0f : r < 0.18f ? std::numeric_limits<float>::quiet_NaN()
                                      : r < 0.21f ? std::numeric_limits<float>::infinity() : r < 0.23f ? -0.5f
                                      : r < 0.4f ? 0.9f + 0.05f * u(rng) : 0.7f + 0.03f * u(rng);  // jumps of more and less than 2 cm
                }
            const cv::Mat half = downsampleDepth(d, jump);
            ASSERT_EQ(half.size(), cv::Size((cols + 1) / 2, (rows + 1) / 2));
            for (int y = 0; y < half.rows; ++y)
                for (int x = 0; x < half.cols; ++x) {
                    std::vector<float> s;
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx)
                            if (2 * y + dy < rows && 2 * x + dx < cols && d.at<float>(2 * y + dy, 2 * x + dx) > 0)
                                s.push_back(d.at<float>(2 * y + dy, 2 * x + dx));
                    float want = 0;
                    if (!s.empty()) {
                        const float zmin = *std::min_element(s.begin(), s.end());
                        float sum = 0;
                        int cnt = 0;
                        for (float z : s)
                            if (z - zmin < jump) sum += z, ++cnt;
                        want = sum / cnt;  // NaN when every valid sample is +inf
                    }
                    const float got = half.at<float>(y, x);
                    if (std::isnan(want)) {
                        EXPECT_TRUE(std::isnan(got)) << cols << "x" << rows << " at " << x << "," << y;
                    } else {
                        ASSERT_EQ(std::memcmp(&want, &got, sizeof(float)), 0)
                            << cols << "x" << rows << " at " << x << "," << y << ": " << want << " vs " << got;
                    }
                }
        }
}

// pushCropped keeps each frame only near its region: a region that moves within the margin is
// smoothed as with whole frames; past it, the older frames have no samples there.
TEST(TemporalFilter, CroppedHistoryCoversTheRegionAndItsMargin) {
    TemporalFilterOptions o;
    o.decay = 1.0;
    const int m = TemporalDepthFilter::kCroppedKeepMarginPx;
    TemporalDepthFilter filt(o);
    const int W = 4 * m + 40;
    filt.pushCropped(cv::Mat(8, W, CV_32F, cv::Scalar(1.000f)), cv::Rect(0, 0, 10, 8));
    // The next region lies just inside the first one's margin, then one past it.
    const cv::Mat in = filt.pushCropped(cv::Mat(8, W, CV_32F, cv::Scalar(1.002f)), cv::Rect(10 + m - 4, 0, 4, 8));
    EXPECT_FLOAT_EQ(in.at<float>(0, 0), 1.001f);  // both frames
    TemporalDepthFilter filt2(o);
    filt2.pushCropped(cv::Mat(8, W, CV_32F, cv::Scalar(1.000f)), cv::Rect(0, 0, 10, 8));
    const cv::Mat out = filt2.pushCropped(cv::Mat(8, W, CV_32F, cv::Scalar(1.002f)), cv::Rect(10 + m + 2, 0, 4, 8));
    EXPECT_FLOAT_EQ(out.at<float>(0, 0), 1.002f);  // the first frame was not kept there
}

TEST(TemporalFilter, AveragesValidSamplesAndGatesMotion) {
    TemporalFilterOptions plain;
    plain.decay = 1.0;  // plain 5-frame average
    TemporalDepthFilter filt(plain);
    cv::Mat out;
    for (int i = 0; i < 5; ++i) {
        cv::Mat d(4, 4, CV_32F, cv::Scalar(1.0f + 0.0005f * i));
        d.at<float>(0, 0) = i == 2 ? 0.0f : d.at<float>(0, 0);   // one invalid sample
        d.at<float>(1, 1) = i == 4 ? 1.5f : 1.0f;                // a jump (motion) in the newest frame
        d.at<float>(2, 2) = i == 4 ? 0.0f : 1.0f;                // invalid now
        out = filt.push(d);
    }
    EXPECT_NEAR(out.at<float>(3, 3), 1.001f, 1e-6);  // mean of 1.000..1.002
    EXPECT_NEAR(out.at<float>(0, 0), (1.0f + 1.0005f + 1.0015f + 1.002f) / 4, 1e-6);
    EXPECT_FLOAT_EQ(out.at<float>(1, 1), 1.5f);                                // old samples gated out
    EXPECT_FLOAT_EQ(out.at<float>(2, 2), 0.0f);                                // no ghost from history
    EXPECT_EQ(filt.size(), 5);
    TemporalFilterOptions o;
    o.fillHoles = true;
    TemporalDepthFilter fill(o);
    fill.push(cv::Mat(2, 2, CV_32F, cv::Scalar(2.0f)));
    const cv::Mat r = fill.push(cv::Mat(2, 2, CV_32F, cv::Scalar(0.0f)));
    EXPECT_FLOAT_EQ(r.at<float>(0, 0), 2.0f);
    EXPECT_THROW(TemporalDepthFilter(TemporalFilterOptions{0}), InvalidInputError);
}

TEST(FaceCrop, FindsTheHeadInFrontOfAWall) {
    const Intrinsics k = Intrinsics::kinect();
    const test::AnalyticScene s = test::AnalyticScene::faceLike();
    const cv::Mat d = s.render(k);
    const FaceCropResult c = cropFace(d, k);
    ASSERT_TRUE(c.found) << c.report();
    EXPECT_NEAR(c.nearestDepth, 0.635, 0.003);  // nose sphere tip
    // The head (centre at the optical axis) is inside the box, the wall is not in the mask.
    EXPECT_TRUE(c.box.contains(cv::Point(320, 240)));
    EXPECT_EQ(c.mask.at<unsigned char>(5, 5), 0);
    const cv::Mat empty(480, 640, CV_32F, cv::Scalar(0));
    EXPECT_FALSE(cropFace(empty, k).found);
}
