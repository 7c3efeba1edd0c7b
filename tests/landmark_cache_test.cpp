// The landmark model cache (detect/landmark_model_cache.hpp, DlibLandmarkOptions::useCache):
// the file format refuses stale, truncated and altered caches with a clear error; the
// detector falls back to dlib's model file and rewrites the cache (any refusal takes the
// same path: a damaged file is the one tested), and gives exactly the landmarks of dlib's
// own predictor from a fresh cache, a cache hit and a rewritten cache.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "detect/landmark_model_cache.hpp"
#include "test_support.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/model/default_data.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

/// A small predictor with every field filled: 3 parts, 2 cascades, depth-2 trees.
detail::PredictorModel smallModel() {
    detail::PredictorModel m;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    m.initialShape = {0.2f, 0.3f, 0.8f, 0.3f, 0.5f, 0.7f};
    for (int c = 0; c < 2; ++c) {
        detail::PredictorCascade cas;
        for (uint32_t i = 0; i < 10; ++i) {
            cas.anchor.push_back(i % 3);
            cas.deltas.insert(cas.deltas.end(), {u(rng), u(rng)});
        }
        for (int t = 0; t < 4; ++t) {
            detail::PredictorTree tree;
            for (uint32_t k = 0; k < 3; ++k) {
                tree.idx1.push_back((k * 3 + t) % 10);
                tree.idx2.push_back((k * 7 + c) % 10);
                tree.thresh.push_back(u(rng));
            }
            for (int k = 0; k < 4 * 6; ++k) tree.leaves.push_back(u(rng));
            cas.trees.push_back(tree);
        }
        m.cascades.push_back(cas);
    }
    return m;
}

std::string errorOf(const std::string& bytes, const detail::PredictorSource& src) {
    // an aligned copy, as a mapped file is
    std::vector<uint64_t> aligned((bytes.size() + 7) / 8);
    std::memcpy(aligned.data(), bytes.data(), bytes.size());
    try {
        detail::parsePredictorCache(reinterpret_cast<const char*>(aligned.data()), bytes.size(), src, "c.wlmc");
    } catch (const IoError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(LandmarkModelCache, FormatRoundTripsAndRefusesStaleTruncatedOrAlteredFiles) {
    const detail::PredictorModel m = smallModel();
    const detail::PredictorSource src{"/models/sp.dat", 99693937, 1700000000123456789};
    const std::string bytes = detail::encodePredictorCache(m, src);
    std::vector<uint64_t> aligned((bytes.size() + 7) / 8);
    std::memcpy(aligned.data(), bytes.data(), bytes.size());
    const detail::PredictorView v =
        detail::parsePredictorCache(reinterpret_cast<const char*>(aligned.data()), bytes.size(), src, "c.wlmc");
    ASSERT_EQ(v.shapeSize, 6u);
    EXPECT_EQ(std::vector<float>(v.initialShape, v.initialShape + 6), m.initialShape);
    ASSERT_EQ(v.cascades.size(), 2u);
    for (size_t c = 0; c < 2; ++c) {
        const auto& a = v.cascades[c];
        const auto& b = m.cascades[c];
        ASSERT_EQ(a.pixels, 10u);
        EXPECT_EQ(std::vector<uint32_t>(a.anchor, a.anchor + 10), b.anchor);
        EXPECT_EQ(std::vector<float>(a.deltas, a.deltas + 20), b.deltas);
        ASSERT_EQ(a.trees.size(), 4u);
        for (size_t t = 0; t < 4; ++t) {
            ASSERT_EQ(a.trees[t].splits, 3u);
            EXPECT_EQ(std::vector<uint32_t>(a.trees[t].idx1, a.trees[t].idx1 + 3), b.trees[t].idx1);
            EXPECT_EQ(std::vector<uint32_t>(a.trees[t].idx2, a.trees[t].idx2 + 3), b.trees[t].idx2);
            EXPECT_EQ(std::vector<float>(a.trees[t].thresh, a.trees[t].thresh + 3), b.trees[t].thresh);
            EXPECT_EQ(std::vector<float>(a.trees[t].leaves, a.trees[t].leaves + 24), b.trees[t].leaves);
        }
    }
    EXPECT_EQ(errorOf(bytes, {}), "");  // no source check asked for

    // Stale: the model file changed (size or time) or is another file.
    detail::PredictorSource later = src;
    later.mtimeNs += 1;
    EXPECT_NE(errorOf(bytes, later).find("stale"), std::string::npos) << errorOf(bytes, later);
    detail::PredictorSource bigger = src;
    bigger.size += 1;
    EXPECT_NE(errorOf(bytes, bigger).find("stale"), std::string::npos);
    detail::PredictorSource other = src;
    other.path = "/elsewhere/sp.dat";
    EXPECT_NE(errorOf(bytes, other).find("made from /models/sp.dat"), std::string::npos);

    // Truncated anywhere, one bit flipped anywhere, or not a cache at all.
    for (size_t n : {size_t(0), size_t(20), size_t(60), bytes.size() / 2, bytes.size() - 1}) {
        const std::string e = errorOf(bytes.substr(0, n), src);
        EXPECT_FALSE(e.empty()) << n;
        EXPECT_NE(e.find("c.wlmc"), std::string::npos) << e;
    }
    EXPECT_NE(errorOf(bytes.substr(0, bytes.size() - 4), src).find("truncated"), std::string::npos);
    for (size_t at : {size_t(64), size_t(70), bytes.size() / 2, bytes.size() - 1}) {  // the payload (after header and path)
        std::string bad = bytes;
        bad[at] = static_cast<char>(bad[at] ^ 0x10);
        EXPECT_NE(errorOf(bad, src).find("checksum mismatch"), std::string::npos) << at << ": " << errorOf(bad, src);
    }
    EXPECT_NE(errorOf(std::string(200, 'x'), src).find("not a cache file"), std::string::npos);
    std::string version = bytes;
    version[8] = 9;
    EXPECT_NE(errorOf(version, src).find("format version 9"), std::string::npos);

    // Sealed blobs (the face detector's cache).
    const std::string blob = detail::sealBlob("dlib 19.24.0", "payload bytes");
    EXPECT_EQ(detail::openBlob(blob.data(), blob.size(), "dlib 19.24.0", "f"), "payload bytes");
    EXPECT_THROW(detail::openBlob(blob.data(), blob.size(), "dlib 19.25.0", "f"), IoError);
    std::string flipped = blob;
    flipped.back() = 'X';
    EXPECT_THROW(detail::openBlob(flipped.data(), flipped.size(), "dlib 19.24.0", "f"), IoError);
    EXPECT_THROW(detail::openBlob(blob.data(), blob.size() - 1, "dlib 19.24.0", "f"), IoError);
}

TEST(LandmarkModelCache, CacheFileNameFollowsTheModelPath) {
    const std::string a = detail::predictorCachePath("/c", "/usr/share/dlib/shape_predictor_68_face_landmarks.dat");
    EXPECT_EQ(a.rfind("/c/shape_predictor_68_face_landmarks_", 0), 0u) << a;
    EXPECT_NE(a, detail::predictorCachePath("/c", "/opt/shape_predictor_68_face_landmarks.dat"));
    EXPECT_EQ(a, detail::predictorCachePath("/c", "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"));
}

#if WRINKLE_HAVE_DLIB
namespace {

bool sameLandmarks(const FaceLandmarks& a, const FaceLandmarks& b) {
    if (a.points.size() != b.points.size() || a.faceBoxes.size() != b.faceBoxes.size()) return false;
    for (size_t i = 0; i < a.points.size(); ++i)
        if (a.points[i] != b.points[i]) return false;
    for (size_t i = 0; i < a.faceBoxes.size(); ++i)
        if (a.faceBoxes[i] != b.faceBoxes[i]) return false;
    return true;
}

/// Renders of the repository's ICT face (frontal, turned, tilted) and the Biden portrait
/// when ../shared is there.
std::vector<cv::Mat> faceImages() {
    const Rig rig = loadDefaultFaceModel().rig;
    std::vector<cv::Mat> out;
    CaptureOptions co;
    co.intrinsics = {1000, 1000, 319.5, 239.5, 640, 480};
    co.rgb.exposure = 0.7;
    const double poses[3][3] = {{0, 0, 0}, {25, 5, 0}, {-15, -8, 10}};
    for (const auto& p : poses)
        out.push_back(renderCapture(rig, Eigen::VectorXd::Zero(rig.numShapes()), frontalHeadPose(rig, 0.55, p[0], p[1], p[2]), co).rgb);
    const std::string data = test::dataDir();
    if (!data.empty() && fs::exists(data + "/photos/biden.jpg")) out.push_back(readColorImage(data + "/photos/biden.jpg"));
    return out;
}

}  // namespace

TEST(LandmarkModelCache, DetectorGivesDlibsLandmarksWithoutACacheAndFromAFreshACachedAndARewrittenOne) {
    if (!fs::is_regular_file(defaultLandmarkModelPath())) GTEST_SKIP() << "dlib model not installed: " << defaultLandmarkModelPath();
    const fs::path dir = test::tempDir("landmark_cache");
    const std::vector<cv::Mat> images = faceImages();

    DlibLandmarkOptions plain;
    plain.useCache = false;
    std::vector<FaceLandmarks> reference;
    {
        DlibLandmarkDetector d(plain);
        EXPECT_NE(d.loadReport().find("cache off"), std::string::npos) << d.loadReport();
        for (const cv::Mat& img : images) reference.push_back(d.detect(img));
    }
    for (const auto& lm : reference) ASSERT_TRUE(lm.found()) << lm.report();

    // A cache folder that cannot be made (under a file): the model still loads, the same
    // landmarks come out, and the report says the cache was not written.
    std::ofstream(dir / "file") << "x";
    DlibLandmarkOptions unwritable;
    unwritable.cacheDir = (dir / "file" / "cache").string();
    {
        DlibLandmarkDetector d(unwritable);
        EXPECT_NE(d.loadReport().find("cache not written"), std::string::npos) << d.loadReport();
        for (size_t i = 0; i < images.size(); ++i) EXPECT_TRUE(sameLandmarks(d.detect(images[i]), reference[i])) << i;
    }

    DlibLandmarkOptions cached;
    cached.cacheDir = (dir / "cache").string();
    const std::string cacheFile = detail::predictorCachePath(cached.cacheDir, cached.modelPath);
    const auto check = [&](const char* what, const char* reportHas) {
        DlibLandmarkDetector d(cached);
        EXPECT_NE(d.loadReport().find(reportHas), std::string::npos) << what << ": " << d.loadReport();
        for (size_t i = 0; i < images.size(); ++i)
            EXPECT_TRUE(sameLandmarks(d.detect(images[i]), reference[i])) << what << ", image " << i;
        return d.loadSeconds();
    };
    check("first use", "no cache yet");
    ASSERT_TRUE(fs::is_regular_file(cacheFile));
    EXPECT_TRUE(fs::is_regular_file(dir / "cache" / "frontal_face_detector.wlmc"));
    EXPECT_LT(fs::file_size(cacheFile), fs::file_size(cached.modelPath));  // compact: raw floats, no text
    check("cache hit", "face detector from cache");
    const std::string hit = [&] { DlibLandmarkDetector d(cached); return d.loadReport(); }();
    EXPECT_EQ(hit.rfind("cache " + cacheFile, 0), 0u) << hit;

    // Damage both files in place: each is refused with its reason, the model file and
    // dlib's detector take over, and both caches are written again.
    {
        std::fstream f(cacheFile, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(static_cast<std::streamoff>(fs::file_size(cacheFile) / 2));
        f.put('\x7f');
    }
    fs::resize_file(dir / "cache" / "frontal_face_detector.wlmc", 1000);
    check("damaged cache", "checksum mismatch");
    const std::string again = [&] { DlibLandmarkDetector d(cached); return d.loadReport(); }();
    EXPECT_EQ(again.rfind("cache " + cacheFile, 0), 0u) << again;
    EXPECT_NE(again.find("face detector from cache"), std::string::npos) << again;
    fs::remove_all(dir);
}

// The tracking setting (12 of the 15 cascade levels, useDlibTrackingOptions) from the cache runs
// the levels packed for the per-frame walk (splits side by side, leaves copied): the landmarks of
// dlib's own predictor cut to those levels, bit for bit, on the face boxes dlib finds.
TEST(LandmarkModelCache, PackedTrackingLevelsGiveDlibsLandmarks) {
    if (!fs::is_regular_file(defaultLandmarkModelPath())) GTEST_SKIP() << "dlib model not installed: " << defaultLandmarkModelPath();
    const fs::path dir = test::tempDir("landmark_cache_packed");
    const std::vector<cv::Mat> images = faceImages();
    DlibLandmarkOptions o;
    o.cascadeLevels = 12;  // useDlibTrackingOptions's (track/rgb_landmarks.hpp)
    o.cacheDir = (dir / "cache").string();
    DlibLandmarkOptions plain = o;
    plain.useCache = false;
    DlibLandmarkDetector packed(o), reference(plain);
    EXPECT_NE(reference.loadReport().find("cache off"), std::string::npos) << reference.loadReport();
    for (size_t i = 0; i < images.size(); ++i) {
        const FaceLandmarks r = reference.detect(images[i]);
        ASSERT_TRUE(r.found()) << i << ": " << r.report();
        EXPECT_TRUE(sameLandmarks(packed.detect(images[i]), r)) << "image " << i;
        // The tracked-box step (RgbLandmarker between searches) on a shifted box.
        const cv::Rect2f box(r.faceBox.x + 3, r.faceBox.y - 2, r.faceBox.width, r.faceBox.height);
        const FaceLandmarks a = packed.detectInBox(images[i], box), b = reference.detectInBox(images[i], box);
        ASSERT_TRUE(a.found() && b.found()) << i;
        EXPECT_EQ(a.points, b.points) << "image " << i;
    }
    fs::remove_all(dir);
}

#endif
