// The landmark model cache file (see landmark_model_cache.hpp): writer and checked reader.
//
// Layout (little-endian, the machines the library targets):
//   header  char magic[8] "WRKLLMC\0", u32 version, u32 pathBytes, u64 sourceSize,
//           i64 sourceMtimeNs, u64 payloadBytes, u64 checksum (of everything after it)
//   path    pathBytes bytes: the model file the cache was made from, then zeros up to a
//           multiple of 8 bytes (payloadBytes counts from there)
//   payload u32 shapeSize, f32 initialShape[shapeSize], u32 cascades, then per cascade
//           u32 pixels, u32 trees, u32 anchor[pixels], f32 deltas[2 pixels], and per tree
//           u32 splits, u32 idx1[splits], u32 idx2[splits], f32 thresh[splits],
//           f32 leaves[(splits + 1) shapeSize]
#include "landmark_model_cache.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "wrinkle/error.hpp"

namespace wrinkle::detail {

namespace {

constexpr char kMagic[8] = {'W', 'R', 'K', 'L', 'L', 'M', 'C', '\0'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 48;
constexpr uint32_t kMaxPathBytes = 1 << 16, kMaxShapeSize = 2 * 1000, kMaxCascades = 100, kMaxPixels = 100000,
                   kMaxTrees = 100000, kMaxSplits = (1u << 16) - 1;

uint64_t mix(uint64_t x) {  // a 64-bit finalizer (xor-shift-multiply)
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/// Fletcher-style sums over 64-bit words in four lanes (any changed word changes
/// the first sums, a moved one the second): runs at memory speed, which a byte-wise
/// hash over the 65 MB payload would not (a few hundred ms).
uint64_t checksum(const char* p, size_t n) {
    uint64_t a[4] = {1, 2, 3, 4}, b[4] = {0, 0, 0, 0};
    size_t i = 0;
    for (; i + 32 <= n; i += 32) {
        uint64_t w[4];
        std::memcpy(w, p + i, 32);
        for (int k = 0; k < 4; ++k) {
            a[k] += w[k];
            b[k] += a[k];
        }
    }
    uint64_t tail[4] = {0, 0, 0, 0};
    std::memcpy(tail, p + i, n - i);
    for (int k = 0; k < 4; ++k) {
        a[k] += tail[k];
        b[k] += a[k];
    }
    uint64_t h = mix(n);
    for (int k = 0; k < 4; ++k) h = mix(h ^ a[k]) + mix(b[k] + uint64_t(k));
    return h;
}

uint64_t fnv1a(const std::string& s) {
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

template <typename T>
void put(std::string& s, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    s.append(b, sizeof(T));
}

template <typename T>
void putArray(std::string& s, const std::vector<T>& v) {
    s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

/// Reads the payload with every size checked against what is left before it is used.
class Reader {
public:
    Reader(const char* p, size_t n, const std::string& what) : p_(p), end_(p + n), what_(what) {}
    uint32_t count(uint32_t max, const char* name) {
        const uint32_t v = get<uint32_t>();
        if (v > max) fail(std::string(name) + " " + std::to_string(v) + " out of range (at most " + std::to_string(max) + ")");
        return v;
    }
    template <typename T>
    T get() {
        need(sizeof(T));
        T v;
        std::memcpy(&v, p_, sizeof(T));
        p_ += sizeof(T);
        return v;
    }
    template <typename T>
    const T* view(size_t n) {  // in place: the payload is 8-byte aligned, every element 4 bytes
        need(n * sizeof(T));
        const T* v = reinterpret_cast<const T*>(p_);
        p_ += n * sizeof(T);
        return v;
    }
    const float* finite(size_t n, const char* name) {
        const float* v = view<float>(n);
        for (size_t i = 0; i < n; ++i)
            if (!std::isfinite(v[i])) fail(std::string("non-finite value in ") + name);
        return v;
    }
    bool atEnd() const { return p_ == end_; }
    [[noreturn]] void fail(const std::string& problem) const {
        throw IoError(fileMessage(what_, "landmark model cache: " + problem));
    }

private:
    void need(size_t n) const {
        if (static_cast<size_t>(end_ - p_) < n) fail("truncated payload");
    }
    const char* p_;
    const char* end_;
    const std::string& what_;
};

}  // namespace

PredictorSource predictorSource(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    PredictorSource s;
    s.path = path;
    s.size = fs::file_size(path, ec);
    if (ec) throw IoError(fileMessage(path, "cannot read the file size: " + ec.message()));
    const auto t = fs::last_write_time(path, ec);
    if (ec) throw IoError(fileMessage(path, "cannot read the modification time: " + ec.message()));
    s.mtimeNs = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
    return s;
}

std::string encodePredictorCache(const PredictorModel& m, const PredictorSource& source) {
    size_t bytes = kHeaderBytes + source.path.size() + 16 + m.initialShape.size() * 4;
    for (const auto& c : m.cascades) {
        bytes += 8 + c.anchor.size() * 12;
        for (const auto& t : c.trees) bytes += 4 + t.thresh.size() * 12 + t.leaves.size() * 4;
    }
    std::string out;
    out.reserve(bytes);
    out.append(kMagic, sizeof kMagic);
    put(out, kVersion);
    put(out, uint32_t(source.path.size()));
    put(out, source.size);
    put(out, source.mtimeNs);
    put(out, uint64_t(0));  // payload bytes and checksum: filled in below
    put(out, uint64_t(0));
    out += source.path;
    out.append((8 - out.size() % 8) % 8, '\0');  // the payload starts 8-byte aligned
    const size_t payloadStart = out.size();
    put(out, uint32_t(m.initialShape.size()));
    putArray(out, m.initialShape);
    put(out, uint32_t(m.cascades.size()));
    for (const auto& c : m.cascades) {
        put(out, uint32_t(c.anchor.size()));
        put(out, uint32_t(c.trees.size()));
        putArray(out, c.anchor);
        putArray(out, c.deltas);
        for (const auto& t : c.trees) {
            put(out, uint32_t(t.thresh.size()));
            putArray(out, t.idx1);
            putArray(out, t.idx2);
            putArray(out, t.thresh);
            putArray(out, t.leaves);
        }
    }
    const uint64_t payloadBytes = out.size() - payloadStart;
    const uint64_t sum = checksum(out.data() + kHeaderBytes, out.size() - kHeaderBytes);
    std::memcpy(&out[kHeaderBytes - 16], &payloadBytes, 8);
    std::memcpy(&out[kHeaderBytes - 8], &sum, 8);
    return out;
}

PredictorView parsePredictorCache(const char* data, size_t size, const PredictorSource& expected,
                                  const std::string& what) {
    Reader head(data, size, what);
    if (reinterpret_cast<uintptr_t>(data) % 8 != 0)
        throw InvalidInputError("parsePredictorCache: the bytes of " + what + " must be 8-byte aligned");
    if (size < kHeaderBytes || std::memcmp(data, kMagic, sizeof kMagic) != 0) head.fail("not a cache file");
    Reader h(data + sizeof kMagic, kHeaderBytes - sizeof kMagic, what);
    const uint32_t version = h.get<uint32_t>();
    if (version != kVersion)
        head.fail("format version " + std::to_string(version) + ", this build reads " + std::to_string(kVersion));
    const uint32_t pathBytes = h.get<uint32_t>();
    const uint64_t sourceSize = h.get<uint64_t>();
    const int64_t sourceMtime = h.get<int64_t>();
    const uint64_t payloadBytes = h.get<uint64_t>();
    const uint64_t sum = h.get<uint64_t>();
    if (pathBytes > kMaxPathBytes) head.fail("source path of " + std::to_string(pathBytes) + " bytes");
    const size_t padded = (pathBytes + 7) / 8 * 8;
    if (size - kHeaderBytes < padded || size - kHeaderBytes - padded != payloadBytes)
        head.fail("truncated (" + std::to_string(size) + " bytes, the header declares " +
                  std::to_string(kHeaderBytes + padded + payloadBytes) + ")");
    const std::string path(data + kHeaderBytes, pathBytes);
    if (!expected.path.empty()) {
        if (path != expected.path) head.fail("made from " + path + ", not " + expected.path);
        if (sourceSize != expected.size || sourceMtime != expected.mtimeNs)
            head.fail("stale (" + path + " changed since the cache was made: size or modification time differs)");
    }
    if (checksum(data + kHeaderBytes, size - kHeaderBytes) != sum) head.fail("checksum mismatch (the file was altered or damaged)");

    Reader r(data + kHeaderBytes + padded, payloadBytes, what);
    PredictorView m;
    const uint32_t shapeSize = r.count(kMaxShapeSize, "shape size");
    if (shapeSize < 2 || shapeSize % 2) r.fail("shape size " + std::to_string(shapeSize) + " is not a positive even number");
    m.shapeSize = shapeSize;
    m.initialShape = r.finite(shapeSize, "the mean shape");
    const uint32_t cascades = r.count(kMaxCascades, "cascade count");
    if (cascades == 0) r.fail("no cascade");
    m.cascades.resize(cascades);
    for (auto& c : m.cascades) {
        c.pixels = r.count(kMaxPixels, "feature pixel count");
        const uint32_t trees = r.count(kMaxTrees, "tree count");
        c.anchor = r.view<uint32_t>(c.pixels);
        for (uint32_t i = 0; i < c.pixels; ++i)
            if (c.anchor[i] >= shapeSize / 2)
                r.fail("feature pixel anchored to landmark " + std::to_string(c.anchor[i]) + " of " + std::to_string(shapeSize / 2));
        c.deltas = r.finite(2 * size_t(c.pixels), "the feature pixel offsets");
        c.trees.resize(trees);
        for (auto& t : c.trees) {
            t.splits = r.count(kMaxSplits, "split count");
            if (((t.splits + 1) & t.splits) != 0) r.fail("a tree with " + std::to_string(t.splits) + " splits is not complete");
            t.idx1 = r.view<uint32_t>(t.splits);
            t.idx2 = r.view<uint32_t>(t.splits);
            for (uint32_t k = 0; k < t.splits; ++k)
                if (t.idx1[k] >= c.pixels || t.idx2[k] >= c.pixels) r.fail("split feature out of range");
            t.thresh = r.finite(t.splits, "a split threshold");
            t.leaves = r.finite(size_t(t.splits + 1) * shapeSize, "a leaf");
        }
    }
    if (!r.atEnd()) r.fail("trailing bytes after the last tree");
    return m;
}

CacheBytes CacheBytes::map(const std::string& path, size_t maxBytes) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw IoError(fileMessage(path, std::string("cannot open: ") + std::strerror(errno)));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size <= 0 || static_cast<uint64_t>(st.st_size) > maxBytes) {
        ::close(fd);
        throw IoError(fileMessage(path, "cannot read (empty, not a file, or larger than " + std::to_string(maxBytes) + " bytes)"));
    }
    void* p = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    ::close(fd);
    if (p == MAP_FAILED) throw IoError(fileMessage(path, std::string("cannot map: ") + std::strerror(errno)));
    CacheBytes b;
    b.data_ = static_cast<const char*>(p);
    b.size_ = static_cast<size_t>(st.st_size);
    b.mapped_ = true;
    return b;
}

CacheBytes CacheBytes::own(std::string bytes) {
    CacheBytes b;
    b.owned_ = std::move(bytes);
    b.data_ = b.owned_.data();
    b.size_ = b.owned_.size();
    return b;
}

CacheBytes::CacheBytes(CacheBytes&& o) noexcept { *this = std::move(o); }

CacheBytes& CacheBytes::operator=(CacheBytes&& o) noexcept {
    if (this != &o) {
        release();
        mapped_ = o.mapped_;
        size_ = o.size_;
        if (mapped_) {
            data_ = o.data_;
        } else {
            owned_ = std::move(o.owned_);  // moving a long string keeps its buffer
            data_ = owned_.data();
        }
        o.data_ = nullptr;
        o.size_ = 0;
        o.mapped_ = false;
    }
    return *this;
}

CacheBytes::~CacheBytes() { release(); }

void CacheBytes::release() {
    if (mapped_ && data_) ::munmap(const_cast<char*>(data_), size_);
    data_ = nullptr;
    size_ = 0;
    mapped_ = false;
    owned_.clear();
}

namespace {
constexpr char kBlobMagic[8] = {'W', 'R', 'K', 'L', 'B', 'L', 'O', 'B'};
}

std::string sealBlob(const std::string& key, const std::string& payload) {
    std::string sealed = key + payload, out(kBlobMagic, sizeof kBlobMagic);
    put(out, uint32_t(key.size()));
    put(out, uint64_t(payload.size()));
    put(out, checksum(sealed.data(), sealed.size()));
    return out + sealed;
}

std::string openBlob(const char* data, size_t size, const std::string& key, const std::string& what) {
    Reader r(data, size, what);
    if (size < 28 || std::memcmp(data, kBlobMagic, sizeof kBlobMagic) != 0) r.fail("not a cache file");
    Reader h(data + 8, 20, what);
    const uint32_t keyBytes = h.get<uint32_t>();
    const uint64_t payloadBytes = h.get<uint64_t>();
    const uint64_t sum = h.get<uint64_t>();
    if (keyBytes > kMaxPathBytes || size - 28 < keyBytes || size - 28 - keyBytes != payloadBytes) r.fail("truncated");
    if (std::string(data + 28, keyBytes) != key) r.fail("stale (made by " + std::string(data + 28, keyBytes) + ", not " + key + ")");
    if (checksum(data + 28, size - 28) != sum) r.fail("checksum mismatch (the file was altered or damaged)");
    return std::string(data + 28 + keyBytes, payloadBytes);
}

uint64_t cacheChecksum(const char* data, size_t size) { return checksum(data, size); }

std::string predictorCachePath(const std::string& cacheDir, const std::string& modelPath) {
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a(modelPath)));
    return (std::filesystem::path(cacheDir) / (std::filesystem::path(modelPath).stem().string() + "_" + hex + ".wlmc")).string();
}

}  // namespace wrinkle::detail
