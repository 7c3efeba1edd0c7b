// The landmark model cache (internal): dlib's 68-point shape predictor as plain
// arrays, and a compact binary file of them that loads in a tenth of a second
// where dlib's own deserialization of shape_predictor_68_face_landmarks.dat takes
// about a second (it parses 16 million floats one by one).
//
// The cache is derived from a model file the user has (never shipped): it lives in
// the user's cache folder, names its source (path, size, modification time) and
// seals its payload with a checksum; a reader that finds it stale, truncated or
// altered says so, and the caller falls back to the source file (and rewrites the
// cache). No dlib here: dlib_landmarks.cpp converts to and from dlib's types, and
// the fuzz target parses this format alone.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace wrinkle::detail {

/// One regression tree of the cascade: a complete binary tree of `splits` (pixel
/// pair and threshold, breadth first) and splits + 1 leaves of `shapeSize` floats.
struct PredictorTree {
    std::vector<uint32_t> idx1, idx2;  ///< feature pixel pair of each split
    std::vector<float> thresh;         ///< split threshold (difference of the two pixels)
    std::vector<float> leaves;         ///< (splits + 1) x shapeSize, leaf after leaf
};

/// One level of the cascade: its feature pixels (anchored to a landmark of the
/// mean shape, with an offset) and its trees.
struct PredictorCascade {
    std::vector<uint32_t> anchor;      ///< landmark each feature pixel is anchored to
    std::vector<float> deltas;         ///< 2 x pixels: offset from the anchor (x, y), mean-shape frame
    std::vector<PredictorTree> trees;
};

/// A 68-point (or any) ensemble-of-regression-trees shape predictor as arrays.
struct PredictorModel {
    std::vector<float> initialShape;   ///< mean shape, x0 y0 x1 y1 ... (2 x parts)
    std::vector<PredictorCascade> cascades;
};

/// What identifies the file a cache was made from.
struct PredictorSource {
    std::string path;                  ///< absolute path
    uint64_t size = 0;                 ///< bytes
    int64_t mtimeNs = 0;               ///< last modification time (file clock, ns)
};

/// Size and modification time of `path` (absolute). Throws IoError naming it when
/// it cannot be queried.
PredictorSource predictorSource(const std::string& path);

/// The cache file's bytes for `model` made from `source` (the payload starts 8-byte
/// aligned, so that a mapped file can be read in place).
std::string encodePredictorCache(const PredictorModel& model, const PredictorSource& source);

/// One tree of a parsed cache, pointing into the cache's bytes.
struct PredictorTreeView {
    uint32_t splits = 0;
    const uint32_t* idx1 = nullptr;
    const uint32_t* idx2 = nullptr;
    const float* thresh = nullptr;
    const float* leaves = nullptr;     ///< (splits + 1) x shapeSize
};

/// One cascade level of a parsed cache, pointing into the cache's bytes.
struct PredictorCascadeView {
    uint32_t pixels = 0;
    const uint32_t* anchor = nullptr;
    const float* deltas = nullptr;     ///< 2 x pixels
    std::vector<PredictorTreeView> trees;
};

/// A parsed cache: the predictor's arrays where they lie in the cache's bytes (a
/// memory-mapped file: nothing is copied), valid while those bytes are.
struct PredictorView {
    uint32_t shapeSize = 0;            ///< 2 x parts
    const float* initialShape = nullptr;
    std::vector<PredictorCascadeView> cascades;
};

/// Parses cache bytes (`data` 8-byte aligned, e.g. a mapped file). Throws IoError whose
/// message names `what` and the problem (not a cache, another format version, made
/// from another file or an older copy of it, truncated, checksum mismatch, structure
/// out of range, non-finite values) when they are not a valid cache of `expected`
/// (expected.path empty: any source). Every index of the result is in range.
PredictorView parsePredictorCache(const char* data, size_t size, const PredictorSource& expected,
                                  const std::string& what);

/// Bytes that stay put: a read-only mapping of a cache file, or an owned buffer.
class CacheBytes {
public:
    CacheBytes() = default;
    /// Maps `path` read-only (the cache is only ever replaced by a rename, never
    /// rewritten in place, so the mapping stays valid). Throws IoError naming it when it
    /// cannot, or when the file is empty or larger than `maxBytes`.
    static CacheBytes map(const std::string& path, size_t maxBytes = size_t(1) << 30);
    /// Takes `bytes` (the std::string's buffer is at least 8-byte aligned).
    static CacheBytes own(std::string bytes);
    CacheBytes(CacheBytes&& o) noexcept;
    CacheBytes& operator=(CacheBytes&& o) noexcept;
    CacheBytes(const CacheBytes&) = delete;
    CacheBytes& operator=(const CacheBytes&) = delete;
    ~CacheBytes();
    const char* data() const { return data_; }
    size_t size() const { return size_; }

private:
    void release();
    const char* data_ = nullptr;
    size_t size_ = 0;
    bool mapped_ = false;
    std::string owned_;
};

/// A small sealed file (the face detector's serialized form): `payload` under a key
/// (e.g. the dlib version it was made with) and a checksum.
std::string sealBlob(const std::string& key, const std::string& payload);
/// The payload of sealBlob() bytes; throws IoError naming `what` when they are not a
/// sealed blob of `key` (another key: stale) or were altered or truncated.
std::string openBlob(const char* data, size_t size, const std::string& key, const std::string& what);

/// The checksum the cache's header holds (of every byte after the header); for the
/// fuzz target, which seals its inputs so that the structural checks get fuzzed.
uint64_t cacheChecksum(const char* data, size_t size);

/// The cache file of model `modelPath` in `cacheDir`: <stem>_<16 hex digits of the
/// path's hash>.wlmc, so that models at different paths do not share one.
std::string predictorCachePath(const std::string& cacheDir, const std::string& modelPath);

}  // namespace wrinkle::detail
