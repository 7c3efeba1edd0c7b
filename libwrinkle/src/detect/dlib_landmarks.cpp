// dlib backend of the landmark interface: HOG frontal face detector + 68-point
// shape predictor, loaded through the landmark model cache (landmark_model_cache.hpp)
// when it can be. Compiled only when dlib is found (CMake drops dlib_*.cpp
// otherwise; landmarks.cpp then provides a throwing fallback). dlib's heavy
// headers stay in this file.
#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>
#include <dlib/revision.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>
#include <sstream>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "detail/fs_query.hpp"
#include "landmark_model_cache.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle {

namespace {

using Clock = std::chrono::steady_clock;

cv::Mat toGrey8(const cv::Mat& image) {
    if (image.empty()) throw InvalidInputError("DlibLandmarkDetector: empty image");
    cv::Mat img8;
    if (image.depth() == CV_8U) img8 = image;
    else if (image.depth() == CV_16U) image.convertTo(img8, CV_8U, 1.0 / 257.0);
    else if (image.depth() == CV_32F) image.convertTo(img8, CV_8U, 255.0);
    else throw InvalidInputError("DlibLandmarkDetector: unsupported pixel depth (need 8-bit, 16-bit or float)");
    cv::Mat grey;
    switch (img8.channels()) {
        case 1: grey = img8; break;
        case 3: cv::cvtColor(img8, grey, cv::COLOR_BGR2GRAY); break;
        case 4: cv::cvtColor(img8, grey, cv::COLOR_BGRA2GRAY); break;
        default: throw InvalidInputError("DlibLandmarkDetector: unsupported channel count " + std::to_string(img8.channels()));
    }
    return grey;
}

/// Floats in an anonymous mapping that asks for transparent huge pages (Linux; a plain heap
/// buffer elsewhere): the packed leaves of the shape predictor (about 50 MB for 12 levels), read
/// at about 6000 scattered places per frame.
class LeafBuffer {
public:
    LeafBuffer() = default;
    LeafBuffer(const LeafBuffer&) = delete;
    LeafBuffer& operator=(const LeafBuffer&) = delete;
    ~LeafBuffer() { release(); }
    float* allocate(size_t count) {
        release();
#if defined(__linux__)
        constexpr size_t kHuge = size_t(2) << 20;
        mapped_ = (count * sizeof(float) + kHuge - 1) / kHuge * kHuge;
        void* p = mmap(nullptr, mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (p != MAP_FAILED) {
            madvise(p, mapped_, MADV_HUGEPAGE);  // advice only: without it the buffer still works
            data_ = static_cast<float*>(p);
            return data_;
        }
        mapped_ = 0;
#endif
        heap_.assign(count, 0.f);
        data_ = heap_.data();
        return data_;
    }

private:
    void release() {
#if defined(__linux__)
        if (mapped_) munmap(data_, mapped_);
#endif
        mapped_ = 0, data_ = nullptr;
        heap_.clear();
    }
    float* data_ = nullptr;
    size_t mapped_ = 0;
    std::vector<float> heap_;
};

/// The 68-point predictor evaluated on a parsed cache (landmark_model_cache.hpp) in place:
/// the cascade of shape_predictor::operator() (dlib/image_processing/shape_predictor.h),
/// with dlib's own feature pixel extraction and transforms, and the trees and leaves read
/// where they lie in the mapped cache file. Same arithmetic in the same order as dlib's,
/// so the same landmarks (tests/detect_test.cpp compares them with dlib's).
class CachedPredictor {
public:
    /// `levels` > 0: the cascade levels that operator() will run (DlibLandmarkOptions::cascadeLevels;
    /// 0 = all): only these are packed (see PackedLevel).
    CachedPredictor(detail::CacheBytes bytes, const detail::PredictorSource& source, const std::string& what, int levels = 0)
        : bytes_(std::move(bytes)), view_(detail::parsePredictorCache(bytes_.data(), bytes_.size(), source, what)) {
        initial_.set_size(view_.shapeSize);
        std::copy_n(view_.initialShape, view_.shapeSize, initial_.begin());
        for (const auto& c : view_.cascades) {
            anchors_.emplace_back(c.anchor, c.anchor + c.pixels);
            auto& d = deltas_.emplace_back(c.pixels);
            for (uint32_t i = 0; i < c.pixels; ++i) d[i] = dlib::vector<float, 2>(c.deltas[2 * i], c.deltas[2 * i + 1]);
        }
        pack(levels > 0 ? std::min<size_t>(size_t(levels), view_.cascades.size()) : view_.cascades.size());
    }
    unsigned long numParts() const { return view_.shapeSize / 2; }

    /// The landmarks after the first `levels` cascade levels (0 = all of them).
    template <typename Image>
    dlib::full_object_detection operator()(const Image& img, const dlib::rectangle& rect, int levels = 0) const {
        dlib::matrix<float, 0, 1> current = initial_;
        float* shape = &current(0);
        const uint32_t L = view_.shapeSize;
        std::vector<float> pixels;
        std::vector<const float*> leaves;
        const size_t used = levels > 0 ? std::min<size_t>(static_cast<size_t>(levels), view_.cascades.size()) : view_.cascades.size();
        for (size_t c = 0; c < used; ++c) {
            dlib::impl::extract_feature_pixel_values(img, rect, current, initial_, anchors_[c], deltas_[c], pixels);
            // The trees of a level read only its feature pixels: find every tree's leaf first, with
            // the next trees' splits and the found leaves prefetched (the model is ~95 MB: each tree
            // is a cache and TLB miss when walked one after the other), then add the leaves in
            // dlib's order (the same sums).
            if (c < packed_.size()) {
                walkPacked(packed_[c], pixels.data(), shape, L, leaves);
                continue;
            }
            const auto& trees = view_.cascades[c].trees;
            leaves.resize(trees.size());
            constexpr size_t kAhead = 16;
            for (size_t j = 0; j < trees.size() && j < kAhead; ++j) prefetchSplits(trees[j]);
            for (size_t j = 0; j < trees.size(); ++j) {
                if (j + kAhead < trees.size()) prefetchSplits(trees[j + kAhead]);
                const auto& t = trees[j];
                uint32_t i = 0;
                while (i < t.splits) i = pixels[t.idx1[i]] - pixels[t.idx2[i]] > t.thresh[i] ? 2 * i + 1 : 2 * i + 2;
                const float* leaf = t.leaves + size_t(i - t.splits) * L;
                for (uint32_t k = 0; k < L; k += 16) __builtin_prefetch(leaf + k);
                __builtin_prefetch(leaf + L - 1);
                leaves[j] = leaf;
            }
            for (const float* leaf : leaves)
                for (uint32_t k = 0; k < L; ++k) shape[k] += leaf[k];
        }
        const dlib::point_transform_affine toImage = dlib::impl::unnormalizing_tform(rect);
        std::vector<dlib::point> parts(L / 2);
        for (unsigned long i = 0; i < parts.size(); ++i) parts[i] = toImage(dlib::impl::location(current, i));
        return dlib::full_object_detection(rect, parts);
    }

private:
    /// One cascade level packed for the per-frame walk: every tree's splits side by side (8 bytes
    /// each: the two feature pixels and the threshold; 500 trees of 15 splits = 60 KB a level, so
    /// the splits of all levels stay in the CPU caches from frame to frame, where in the cache
    /// file each tree's splits sit beside its 8.7 KB of leaves, a page and a cache miss per tree),
    /// and the leaves of all trees in one buffer (huge pages where the system gives them: a tree's
    /// leaf is then no TLB miss). The values are the cache's, bit for bit, so the walk finds the
    /// same leaves and adds them in the same order: the same landmarks.
    struct PackedSplit {
        uint16_t idx1, idx2;
        float thresh;
    };
    struct PackedLevel {
        uint32_t splits = 0;              // per tree (a level is packed only when all its trees have as many)
        size_t trees = 0;
        std::vector<PackedSplit> nodes;   // trees x splits, tree after tree, breadth first
        const float* leaves = nullptr;    // trees x (splits + 1) x shapeSize, in leafBuffer_
    };
    void pack(size_t levels);
    void walkPacked(const PackedLevel& lv, const float* pixels, float* shape, uint32_t L, std::vector<const float*>& leaves) const;
    static void prefetchSplits(const detail::PredictorTreeView& t) {
        __builtin_prefetch(t.idx1);
        __builtin_prefetch(t.idx2);
        __builtin_prefetch(t.thresh);
        __builtin_prefetch(t.thresh + t.splits - 1);
    }
    detail::CacheBytes bytes_;
    detail::PredictorView view_;
    dlib::matrix<float, 0, 1> initial_;
    std::vector<std::vector<unsigned long>> anchors_;
    std::vector<std::vector<dlib::vector<float, 2>>> deltas_;
    std::vector<PackedLevel> packed_;     // the first levels (all that operator() runs), or empty
    LeafBuffer leafBuffer_;
};

void CachedPredictor::pack(size_t levels) {
    const uint32_t L = view_.shapeSize;
    size_t floats = 0;
    for (size_t c = 0; c < levels; ++c) {
        const auto& cv = view_.cascades[c];
        if (cv.pixels > 65536 || cv.trees.empty()) return;  // not packable: the cache's own arrays then
        for (const auto& t : cv.trees)
            if (t.splits != cv.trees.front().splits) return;
        floats += cv.trees.size() * size_t(cv.trees.front().splits + 1) * L;
    }
    float* out = leafBuffer_.allocate(floats);
    packed_.resize(levels);
    for (size_t c = 0; c < levels; ++c) {
        const auto& cv = view_.cascades[c];
        PackedLevel& lv = packed_[c];
        lv.splits = cv.trees.front().splits;
        lv.trees = cv.trees.size();
        lv.nodes.resize(lv.trees * lv.splits);
        lv.leaves = out;
        const size_t leafFloats = size_t(lv.splits + 1) * L;
        for (size_t j = 0; j < lv.trees; ++j) {
            const auto& t = cv.trees[j];
            for (uint32_t i = 0; i < lv.splits; ++i)
                lv.nodes[j * lv.splits + i] = {static_cast<uint16_t>(t.idx1[i]), static_cast<uint16_t>(t.idx2[i]), t.thresh[i]};
            std::copy_n(t.leaves, leafFloats, out);
            out += leafFloats;
        }
    }
}

void CachedPredictor::walkPacked(const PackedLevel& lv, const float* pixels, float* shape, uint32_t L,
                                 std::vector<const float*>& leaves) const {
    const size_t leafFloats = size_t(lv.splits + 1) * L;
    leaves.resize(lv.trees);
    const PackedSplit* n = lv.nodes.data();
    for (size_t j = 0; j < lv.trees; ++j, n += lv.splits) {
        uint32_t i = 0;
        while (i < lv.splits) i = pixels[n[i].idx1] - pixels[n[i].idx2] > n[i].thresh ? 2 * i + 1 : 2 * i + 2;
        const float* leaf = lv.leaves + j * leafFloats + size_t(i - lv.splits) * L;
        for (uint32_t k = 0; k < L; k += 16) __builtin_prefetch(leaf + k);
        __builtin_prefetch(leaf + L - 1);
        leaves[j] = leaf;
    }
    for (const float* leaf : leaves)  // dlib's order: the same sums
        for (uint32_t k = 0; k < L; ++k) shape[k] += leaf[k];
}

/// dlib's own deserialization of the whole predictor (the reference path); with `levels` > 0
/// and fewer than the model's cascade levels, the model re-serialized with its first `levels`
/// levels only (DlibLandmarkOptions::cascadeLevels).
dlib::shape_predictor readDlibPredictor(const std::string& path, int levels = 0) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(fileMessage(path, "cannot open the landmark model"));
    dlib::shape_predictor p;
    try {
        if (levels <= 0) {
            dlib::deserialize(p, in);
            return p;
        }
        int version = 0;
        dlib::matrix<float, 0, 1> initial;
        std::vector<std::vector<dlib::impl::regression_tree>> forests;
        std::vector<std::vector<unsigned long>> anchors;
        std::vector<std::vector<dlib::vector<float, 2>>> deltas;
        dlib::deserialize(version, in);
        dlib::deserialize(initial, in);
        dlib::deserialize(forests, in);
        dlib::deserialize(anchors, in);
        dlib::deserialize(deltas, in);
        const size_t keep = std::min(forests.size(), static_cast<size_t>(levels));
        forests.resize(keep), anchors.resize(std::min(anchors.size(), keep)), deltas.resize(std::min(deltas.size(), keep));
        std::stringstream cut;
        dlib::serialize(version, cut);
        dlib::serialize(initial, cut);
        dlib::serialize(forests, cut);
        dlib::serialize(anchors, cut);
        dlib::serialize(deltas, cut);
        dlib::deserialize(p, cut);
    } catch (const std::exception& e) {
        throw IoError(fileMessage(path, std::string("not a dlib shape predictor: ") + e.what()));
    }
    return p;
}

/// The model file's parts, read with dlib's deserialize in the order dlib writes them
/// (shape_predictor.h: version 1, initial shape, forests, anchor indices, deltas).
detail::PredictorModel readDlibParts(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(fileMessage(path, "cannot open the landmark model"));
    detail::PredictorModel m;
    try {
        int version = 0;
        dlib::deserialize(version, in);
        if (version != 1) throw IoError(fileMessage(path, "dlib shape predictor version " + std::to_string(version) + ", not 1"));
        dlib::matrix<float, 0, 1> initial;
        dlib::deserialize(initial, in);
        m.initialShape.assign(initial.begin(), initial.end());
        std::vector<std::vector<dlib::impl::regression_tree>> forests;
        dlib::deserialize(forests, in);
        std::vector<std::vector<unsigned long>> anchors;
        dlib::deserialize(anchors, in);
        std::vector<std::vector<dlib::vector<float, 2>>> deltas;
        dlib::deserialize(deltas, in);
        if (forests.size() != anchors.size() || forests.size() != deltas.size())
            throw IoError(fileMessage(path, "dlib shape predictor with mismatched cascade counts"));
        m.cascades.resize(forests.size());
        for (size_t c = 0; c < forests.size(); ++c) {
            auto& out = m.cascades[c];
            if (anchors[c].size() != deltas[c].size())
                throw IoError(fileMessage(path, "dlib shape predictor with mismatched feature pixel counts"));
            for (unsigned long a : anchors[c]) out.anchor.push_back(static_cast<uint32_t>(a));
            for (const auto& d : deltas[c]) out.deltas.insert(out.deltas.end(), {d.x(), d.y()});
            out.trees.resize(forests[c].size());
            for (size_t t = 0; t < forests[c].size(); ++t) {
                auto& tree = forests[c][t];
                auto& o = out.trees[t];
                for (const auto& sp : tree.splits) {
                    o.idx1.push_back(static_cast<uint32_t>(sp.idx1));
                    o.idx2.push_back(static_cast<uint32_t>(sp.idx2));
                    o.thresh.push_back(sp.thresh);
                }
                if (tree.leaf_values.size() != tree.splits.size() + 1)
                    throw IoError(fileMessage(path, "dlib shape predictor with an incomplete tree"));
                for (const auto& leaf : tree.leaf_values) {
                    if (leaf.size() != initial.size())
                        throw IoError(fileMessage(path, "dlib shape predictor leaf of another size than the shape"));
                    o.leaves.insert(o.leaves.end(), leaf.begin(), leaf.end());
                }
                tree = {};  // keep the peak memory down
            }
        }
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(fileMessage(path, std::string("not a dlib shape predictor: ") + e.what()));
    }
    return m;
}

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(fileMessage(path, "cannot open"));
    const std::streamoff n = in.tellg();
    if (n < 0) throw IoError(fileMessage(path, "cannot read"));
    std::string bytes(static_cast<size_t>(n), '\0');
    in.seekg(0);
    if (!in.read(bytes.data(), n)) throw IoError(fileMessage(path, "cannot read"));
    return bytes;
}

/// Writes `bytes` to `path` (temporary name, then rename); a failure is returned as
/// text (the cache is an optimization: never an error).
std::string writeCacheFile(const std::string& dir, const std::string& path, const std::string& bytes) {
    try {
        ensureDirectory(dir);
        writeAtomically(path, [&](const std::string& tmp) {
            std::ofstream out(tmp, std::ios::binary);
            out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
            out.close();
            if (!out) throw IoError(fileMessage(tmp, "write failed"));
        });
        return "";
    } catch (const std::exception& e) {
        return e.what();
    }
}

std::string dlibVersion() {
    return "dlib " + std::to_string(DLIB_MAJOR_VERSION) + "." + std::to_string(DLIB_MINOR_VERSION) + "." +
           std::to_string(DLIB_PATCH_VERSION);
}

/// dlib's HOG face detector: get_frontal_face_detector() decodes it from data compiled
/// into dlib (~0.4 s); its serialized form, cached in `cacheDir` keyed by dlib's
/// version, loads in a few ms. `report` gets how it was loaded.
dlib::frontal_face_detector loadFaceDetector(const std::string& cacheDir, std::string& report) {
    if (cacheDir.empty()) return dlib::get_frontal_face_detector();
    const std::string path = (std::filesystem::path(cacheDir) / "frontal_face_detector.wlmc").string();
    std::string why = "no cache yet";
    if (detail::isRegularFile(path)) {
        try {
            const std::string bytes = readFile(path);
            std::istringstream in(detail::openBlob(bytes.data(), bytes.size(), dlibVersion(), path));
            dlib::frontal_face_detector d;
            dlib::deserialize(d, in);
            report = "face detector from cache";
            return d;
        } catch (const std::exception& e) {
            why = e.what();
        }
    }
    dlib::frontal_face_detector d = dlib::get_frontal_face_detector();
    std::ostringstream out;
    dlib::serialize(d, out);
    const std::string failed = writeCacheFile(cacheDir, path, detail::sealBlob(dlibVersion(), out.str()));
    report = "face detector from dlib (" + why + (failed.empty() ? "; cached" : "; not cached: " + failed) + ")";
    return d;
}

}  // namespace

struct DlibLandmarkDetector::Impl {
    DlibLandmarkOptions options;
    dlib::frontal_face_detector detector;
    dlib::shape_predictor predictor;           ///< dlib's (no cache)
    std::unique_ptr<CachedPredictor> cached;   ///< or the cache's
    double loadSeconds = 0;
    std::string loadReport;
    /// The 68 points in `box` through whichever predictor was loaded.
    template <typename Image>
    dlib::full_object_detection predict(const Image& img, const dlib::rectangle& box) const {
        return cached ? (*cached)(img, box, options.cascadeLevels) : predictor(img, box);
    }
    /// The 68 points (pixels of `grey`) in `box`, with the options' test-time augmentation:
    /// the points of the box and its jittered copies (boxJitter), each also on the mirrored
    /// image (mirrorAverage), mapped back and averaged. With mirrorAverage, `spread` (when not
    /// null) gets each landmark's distance between the direct and the mirrored runs' points
    /// (of each box, averaged over the boxes: FaceLandmarks::mirrorSpread); else it is cleared.
    std::vector<cv::Point2f> points(const cv::Mat& grey, const dlib::rectangle& box,
                                    std::vector<float>* spread = nullptr) const {
        std::vector<dlib::rectangle> boxes{box};
        // a fixed pattern: shifts right/left/down/up, then larger/smaller, then the diagonals
        static const double kPattern[][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},   {0, -1, 0}, {0, 0, 1},
                                             {0, 0, -1}, {1, 1, 0},  {-1, -1, 0}, {1, -1, 0}, {-1, 1, 0}};
        const int n = std::clamp(options.boxJitter, 0, int(std::size(kPattern)));
        const double js = options.boxJitterScale;
        for (int j = 0; j < n; ++j) {
            const double w = box.width(), h = box.height();
            const double cx = 0.5 * (box.left() + box.right()) + kPattern[j][0] * js * w;
            const double cy = 0.5 * (box.top() + box.bottom()) + kPattern[j][1] * js * h;
            const double sc = 1.0 + kPattern[j][2] * js;
            boxes.emplace_back(std::lround(cx - 0.5 * sc * (w - 1)), std::lround(cy - 0.5 * sc * (h - 1)),
                               std::lround(cx + 0.5 * sc * (w - 1)), std::lround(cy + 0.5 * sc * (h - 1)));
        }
        std::vector<cv::Point2f> sum(size_t(kNumFaceLandmarks), cv::Point2f(0, 0));
        int runs = 0;
        auto add = [&](const std::vector<cv::Point2f>& p) {
            for (size_t i = 0; i < sum.size(); ++i) sum[i] += p[i];
            ++runs;
        };
        auto run = [&](const cv::Mat& g, const dlib::rectangle& b) {
            const dlib::full_object_detection shape = predict(dlib::cv_image<unsigned char>(g), b);
            std::vector<cv::Point2f> p;
            for (unsigned long i = 0; i < shape.num_parts(); ++i)
                p.emplace_back(static_cast<float>(shape.part(i).x()), static_cast<float>(shape.part(i).y()));
            return p;
        };
        std::vector<std::vector<cv::Point2f>> direct;
        for (const auto& b : boxes) {
            direct.push_back(run(grey, b));
            add(direct.back());
        }
        if (spread) spread->clear();
        if (options.mirrorAverage) {
            cv::Mat flipped;
            cv::flip(grey, flipped, 1);
            const long w1 = grey.cols - 1;
            if (spread) spread->assign(size_t(kNumFaceLandmarks), 0.0f);
            for (size_t k = 0; k < boxes.size(); ++k) {
                const auto& b = boxes[k];
                const std::vector<cv::Point2f> m = mirrorLandmarks(
                    run(flipped, dlib::rectangle(w1 - b.right(), b.top(), w1 - b.left(), b.bottom())), grey.cols);
                add(m);
                if (spread)
                    for (size_t i = 0; i < m.size(); ++i)
                        (*spread)[i] += float(cv::norm(m[i] - direct[k][i]) / double(boxes.size()));
            }
        }
        for (auto& p : sum) p *= 1.0f / float(runs);
        return sum;
    }
};

DlibLandmarkDetector::DlibLandmarkDetector(const DlibLandmarkOptions& options) {
    const auto t0 = Clock::now();
    const std::string& path = options.modelPath;
    if (path.empty()) throw InvalidInputError("DlibLandmarkDetector: empty landmark model path");
    if (!detail::isRegularFile(path))
        throw IoError(fileMessage(path, "landmark model not found (install Debian package libdlib-data, or pass "
                                        "the path of shape_predictor_68_face_landmarks.dat)"));
    impl_ = std::make_unique<Impl>();
    impl_->options = options;
    const std::string cacheDir = !options.useCache ? "" : options.cacheDir.empty() ? defaultCacheDir() : options.cacheDir;
    if (cacheDir.empty()) {
        impl_->detector = dlib::get_frontal_face_detector();
        impl_->predictor = readDlibPredictor(path, options.cascadeLevels);
        impl_->loadReport = "dlib " + path + (options.useCache ? " (no cache folder: neither XDG_CACHE_HOME nor HOME is set)" : " (cache off)");
    } else {
        std::string faceReport;
        impl_->detector = loadFaceDetector(cacheDir, faceReport);
        std::error_code ec;
        const std::string absolute = std::filesystem::absolute(path, ec).lexically_normal().string();
        const detail::PredictorSource src = detail::predictorSource(ec ? path : absolute);
        const std::string cache = detail::predictorCachePath(cacheDir, src.path);
        std::string why = "no cache yet";
        if (detail::isRegularFile(cache)) {
            try {
                impl_->cached = std::make_unique<CachedPredictor>(detail::CacheBytes::map(cache), src, cache, options.cascadeLevels);
                impl_->loadReport = "cache " + cache;
            } catch (const Error& e) {
                why = e.what();
            }
        }
        if (!impl_->cached) {
            std::string bytes;
            try {  // dlib's parts -> cache bytes, used now as a later run will use the file
                bytes = detail::encodePredictorCache(readDlibParts(path), src);
            } catch (const Error& e) {
                why += std::string("; not cacheable: ") + e.what();
            }
            if (bytes.empty()) {
                impl_->predictor = readDlibPredictor(path, options.cascadeLevels);
                impl_->loadReport = "dlib " + path + " (" + why + ")";
            } else {
                const std::string failed = writeCacheFile(cacheDir, cache, bytes);
                impl_->cached = std::make_unique<CachedPredictor>(detail::CacheBytes::own(std::move(bytes)), src, cache, options.cascadeLevels);
                impl_->loadReport = "dlib " + path + " (" + why + "); " +
                                    (failed.empty() ? "cache written to " + cache : "cache not written: " + failed);
            }
        }
        impl_->loadReport += "; " + faceReport;
    }
    const unsigned long parts = impl_->cached ? impl_->cached->numParts() : impl_->predictor.num_parts();
    if (parts != static_cast<unsigned long>(kNumFaceLandmarks))
        throw IoError(fileMessage(path, "shape predictor has " + std::to_string(parts) + " parts, need 68"));
    impl_->loadSeconds = std::chrono::duration<double>(Clock::now() - t0).count();
}

DlibLandmarkDetector::~DlibLandmarkDetector() = default;

double DlibLandmarkDetector::loadSeconds() const { return impl_->loadSeconds; }

const std::string& DlibLandmarkDetector::loadReport() const { return impl_->loadReport; }

FaceLandmarks DlibLandmarkDetector::detect(const cv::Mat& image) {
    const auto t0 = Clock::now();
    const cv::Mat grey = toGrey8(image);
    FaceLandmarks lm;
    lm.source = "dlib";
    auto finish = [&]() {
        lm.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        return lm;
    };
    const int longSide = std::max(grey.cols, grey.rows);
    if (std::min(grey.cols, grey.rows) < 40) {
        lm.reason = "no face found (image " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                    " is too small for the face detector)";
        return finish();
    }
    try {
        // Face detection on a scaled copy; small images are tried upsampled too.
        std::vector<double> scales;
        const int maxSide = impl_->options.maxDetectSide;
        scales.push_back(maxSide > 0 && longSide > maxSide ? static_cast<double>(maxSide) / longSide : 1.0);
        if (longSide < 800)
            for (int k = 1; k <= impl_->options.upsampleSmall; ++k) scales.push_back(std::pow(2.0, k));
        std::vector<dlib::rectangle> faces;
        double used = 1.0;
        for (double s : scales) {
            cv::Mat scaled;
            if (s == 1.0) scaled = grey;
            else cv::resize(grey, scaled, cv::Size(), s, s, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
            faces = impl_->detector(dlib::cv_image<unsigned char>(scaled));
            used = s;
            if (!faces.empty()) break;
        }
        lm.facesFound = static_cast<int>(faces.size());
        if (faces.empty()) {
            lm.reason = "no face found by dlib's HOG detector";
            return finish();
        }
        std::stable_sort(faces.begin(), faces.end(),
                         [](const dlib::rectangle& a, const dlib::rectangle& b) { return a.area() > b.area(); });
        for (const auto& f : faces)
            lm.faceBoxes.emplace_back(float(f.left() / used), float(f.top() / used), float(f.width() / used),
                                      float(f.height() / used));
        const int want = impl_->options.faceIndex;
        if (want < 0 || want >= int(faces.size())) {
            lm.reason = "face " + std::to_string(want) + " asked for, but dlib found " + std::to_string(faces.size()) +
                        " face(s) (0 = the largest)";
            return finish();
        }
        lm.faceIndex = want;
        const auto& best = faces[size_t(want)];
        const dlib::rectangle box(std::lround(best.left() / used), std::lround(best.top() / used),
                                  std::lround(best.right() / used), std::lround(best.bottom() / used));
        lm.faceBox = cv::Rect2f(static_cast<float>(box.left()), static_cast<float>(box.top()), static_cast<float>(box.width()),
                                static_cast<float>(box.height()));
        lm.points = impl_->points(grey, box, &lm.mirrorSpread);
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(std::string("DlibLandmarkDetector: dlib failed: ") + e.what());
    }
    return finish();
}

FaceLandmarks DlibLandmarkDetector::detectInBox(const cv::Mat& image, const cv::Rect2f& faceBox) {
    const auto t0 = Clock::now();
    if (image.empty()) throw InvalidInputError("DlibLandmarkDetector: empty image");
    FaceLandmarks lm;
    lm.source = "dlib";
    lm.faceBox = faceBox;
    auto finish = [&]() {
        lm.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        return lm;
    };
    // The predictor reads pixels near the box only: convert the box grown by half its size on each side.
    const cv::Rect full(0, 0, image.cols, image.rows);
    const float mx = 0.5f * faceBox.width, my = 0.5f * faceBox.height;
    const cv::Rect crop = cv::Rect(cv::Rect2f(faceBox.x - mx, faceBox.y - my, faceBox.width + 2 * mx, faceBox.height + 2 * my)) & full;
    if (!(faceBox.width >= 16 && faceBox.height >= 16) || crop.width < 16 || crop.height < 16) {
        lm.reason = "face box outside the image or too small";
        return finish();
    }
    try {
        const cv::Mat grey = toGrey8(image(crop));
        // dlib boxes are inclusive: width = right - left + 1 (FaceLandmarks::faceBox holds that width).
        const long left = std::lround(faceBox.x - crop.x), top = std::lround(faceBox.y - crop.y);
        const dlib::rectangle box(left, top, left + std::lround(faceBox.width) - 1, top + std::lround(faceBox.height) - 1);
        for (const cv::Point2f& p : impl_->points(grey, box, &lm.mirrorSpread))  // grey: the crop (a view, not a copy)
            lm.points.emplace_back(p.x + float(crop.x), p.y + float(crop.y));
        lm.facesFound = 1;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(std::string("DlibLandmarkDetector: dlib failed: ") + e.what());
    }
    return finish();
}

FaceLandmarks DlibLandmarkDetector::detectInRegion(const cv::Mat& image, const cv::Rect& region, double searchScale) {
    const auto t0 = Clock::now();
    if (image.empty()) throw InvalidInputError("DlibLandmarkDetector: empty image");
    if (!(searchScale > 0 && searchScale <= 1))
        throw InvalidInputError("DlibLandmarkDetector::detectInRegion: search scale " + std::to_string(searchScale) +
                                " is not in (0, 1]");
    FaceLandmarks lm;
    lm.source = "dlib";
    auto finish = [&]() {
        lm.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        return lm;
    };
    const cv::Rect crop = region & cv::Rect(0, 0, image.cols, image.rows);
    const int w = static_cast<int>(std::lround(crop.width * searchScale)), h = static_cast<int>(std::lround(crop.height * searchScale));
    if (std::min(w, h) < 40) {
        lm.reason = "no face found (search region " + std::to_string(w) + "x" + std::to_string(h) +
                    " px at scale " + std::to_string(searchScale) + " is too small for the face detector)";
        return finish();
    }
    std::vector<dlib::rectangle> faces;
    try {
        cv::Mat grey = toGrey8(image(crop));
        if (w != crop.width || h != crop.height) {
            cv::Mat scaled;
            cv::resize(grey, scaled, cv::Size(w, h), 0, 0, cv::INTER_AREA);
            grey = scaled;
        }
        faces = impl_->detector(dlib::cv_image<unsigned char>(grey));
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(std::string("DlibLandmarkDetector: dlib failed: ") + e.what());
    }
    if (faces.empty()) {
        lm.reason = "no face found by dlib's HOG detector in the search region";
        return finish();
    }
    std::stable_sort(faces.begin(), faces.end(),
                     [](const dlib::rectangle& a, const dlib::rectangle& b) { return a.area() > b.area(); });
    // Back to image pixels, rounded like detect() rounds a scaled search's box.
    const double sx = static_cast<double>(crop.width) / w, sy = static_cast<double>(crop.height) / h;
    std::vector<cv::Rect2f> boxes;
    for (const auto& f : faces) {
        const long l = std::lround(f.left() * sx) + crop.x, t = std::lround(f.top() * sy) + crop.y;
        const long r = std::lround(f.right() * sx) + crop.x, b = std::lround(f.bottom() * sy) + crop.y;
        boxes.emplace_back(float(l), float(t), float(r - l + 1), float(b - t + 1));
    }
    FaceLandmarks out = detectInBox(image, boxes.front());
    out.faceBoxes = boxes;
    out.facesFound = static_cast<int>(boxes.size());
    lm = out;
    return finish();
}

}  // namespace wrinkle
