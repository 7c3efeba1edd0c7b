// Private data layout of the synth engine: interleaved window data, match fields,
// the two nearest-neighbour engines and a tiny deterministic thread pool.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

namespace wrinkle::synth_detail {

/// 4 floats per pixel: gx, gy, sqrt(lambda) * h, 0 (SIMD-friendly: a 5-wide window row is 5 vec4).
constexpr int kChannels = 4;

/// A window centre in one exemplar (e = -1: none).
struct Match {
    int16_t e = -1, x = 0, y = 0, pad = 0;
    bool operator==(const Match& o) const { return e == o.e && x == o.x && y == o.y; }
};

/// splitmix64-seeded xorshift generator: fast, and deterministic per band.
struct Rng {
    uint64_t s;
    explicit Rng(uint64_t seed) : s(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) { next(); next(); }
    uint32_t next() {
        s ^= s << 13; s ^= s >> 7; s ^= s << 17;
        return static_cast<uint32_t>(s >> 16);
    }
    int below(int n) { return n <= 1 ? 0 : static_cast<int>((static_cast<uint64_t>(next()) * n) >> 32); }
};

inline uint64_t mixSeed(uint64_t a, uint64_t b, uint64_t c = 0, uint64_t d = 0) {
    uint64_t h = 1469598103934665603ull;
    for (uint64_t v : {a, b, c, d}) { h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2); h *= 1099511628211ull; }
    return h;
}

/// One exemplar at one pyramid level.
struct ExemplarLevel {
    int W = 0, H = 0;
    std::vector<float> data;       ///< H*W*kChannels
    std::vector<uint8_t> valid;    ///< 1 where a full window centred there is valid
    std::vector<uint8_t> texel;    ///< 1 where the texel itself is valid (its channels are data, else 0)
    std::vector<int32_t> centres;  ///< y*W+x of valid centres
    cv::Mat h;                     ///< CV_32F heights, mm
    bool isValid(int x, int y) const { return x >= 0 && y >= 0 && x < W && y < H && valid[size_t(y) * W + x]; }
};

/// All exemplars at one level + their k-NN enrichment tables.
struct PatchLibrary {
    int w = 5, r = 2;
    float sqrtLambda = 1;
    std::vector<ExemplarLevel> ex;
    std::vector<int64_t> cum;              ///< cum[e] = valid centres before exemplar e; back() = total
    int k = 0;
    std::vector<std::vector<Match>> knn;   ///< per exemplar, W*H*k
    double gradientSpread = 0;             ///< 1.4826*MAD of gx, gy pooled over valid texels

    Match randomCentre(Rng& rng) const;
    const Match* neighbours(const Match& m) const {
        return knn[m.e].data() + (size_t(m.y) * ex[m.e].W + m.x) * k;
    }
    const float* window(const Match& m) const {
        const ExemplarLevel& L = ex[m.e];
        return L.data.data() + (size_t(m.y - r) * L.W + (m.x - r)) * kChannels;
    }
    size_t stride(int e) const { return size_t(ex[e].W) * kChannels; }
};

/// The input at one level. Window centres lie at least r pixels inside the image
/// (full windows only, like the exemplars'); every pixel is covered by some window.
struct TargetLevel {
    int W = 0, H = 0, r = 2;
    std::vector<float> data;           ///< H*W*kChannels; channel 2 = sqrt(lambda) * current height
    std::vector<int32_t> centres;      ///< y*W+x of window centres, row-major
    std::vector<int32_t> rowStart;     ///< size H+1: centres of row y are [rowStart[y], rowStart[y+1])
    std::vector<int32_t> centreAt;     ///< W*H -> index into centres or -1
    const float* window(int centre) const {
        const int c = centres[centre], x = c % W, y = c / W;
        return data.data() + (size_t(y - r) * W + (x - r)) * kChannels;
    }
    size_t stride() const { return size_t(W) * kChannels; }
};

/// Squared window distance of Eq. 1 with the height channel weighted by hw (0 or 1);
/// stops early (returning a value >= bound) once the partial sum reaches bound.
inline float windowDistance(const float* t, size_t ts, const float* e, size_t es, int w, float hw, float bound) {
    float a0 = 0, a1 = 0, a2 = 0, a3 = 0;
    for (int j = 0; j < w; ++j) {
        const float* p = t + j * ts;
        const float* q = e + j * es;
        for (int i = 0; i < w * kChannels; i += kChannels) {
            const float d0 = p[i] - q[i], d1 = p[i + 1] - q[i + 1], d2 = p[i + 2] - q[i + 2], d3 = p[i + 3] - q[i + 3];
            a0 += d0 * d0; a1 += d1 * d1; a2 += d2 * d2; a3 += d3 * d3;
        }
        const float s = a0 + a1 + hw * a2 + a3;
        if (s >= bound) return s;
    }
    return a0 + a1 + hw * a2 + a3;
}

/// Runs fn(task) for task in [0, n) on `threads` threads (dynamic scheduling).
void parallelFor(int n, int threads, const std::function<void(int)>& fn);

struct SearchParams {
    bool useHeight = true;
    int sweeps = 1;
    int searchSteps = 5;
    int randomCandidates = 1;
    bool enrichment = true;
    bool bothSides = true;  ///< also propagate from the next pixel / row (previous sweep's value)
    int threads = 1;
    uint64_t seed = 1;
};

/// Rows of target centres per band (fixed, so results do not depend on the thread count).
constexpr int kBandRows = 8;

void randomInit(const PatchLibrary& lib, const TargetLevel& t, std::vector<Match>& nnf, uint64_t seed, int threads);
void computeDistances(const PatchLibrary& lib, const TargetLevel& t, const std::vector<Match>& nnf,
                      std::vector<float>& dist, bool useHeight, int threads);
void exactSearch(const PatchLibrary& lib, const TargetLevel& t, std::vector<Match>& nnf, std::vector<float>& dist,
                 bool useHeight, int threads);
void patchMatchSearch(const PatchLibrary& lib, const TargetLevel& t, std::vector<Match>& nnf,
                      std::vector<float>& dist, const SearchParams& p);

/// Builds one library level from exemplar planes (gx, gy, h CV_32F, valid CV_8U 255).
void addExemplar(PatchLibrary& lib, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& h, const cv::Mat& valid);
/// Computes (or loads from / saves to cacheFile when not empty) the k-NN tables.
/// Returns true when loaded from the cache.
bool buildKnn(PatchLibrary& lib, int k, int threads, uint64_t seed, const std::string& cacheFile);
/// Content hash of a library level (data, w, lambda), for cache names.
uint64_t libraryHash(const PatchLibrary& lib);

}  // namespace wrinkle::synth_detail
