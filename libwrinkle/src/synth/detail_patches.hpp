// Private data layout of the synth engine: interleaved window data, match fields,
// the two nearest-neighbour engines and a tiny deterministic thread pool.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace wrinkle::synth_detail {

/// 4 channels per pixel: gx, gy, sqrt(lambda) * h, 0. Each level keeps them as floats
/// (the values) and as 16-bit integers (what the searches read: a 5-wide window row is
/// 40 bytes instead of 80, and SSE2's madd squares and pairs them; FINDINGS: the search
/// is memory-latency bound). Integers are value * scale, scales per library level from
/// the exemplars' largest |gx|, |gy| and |sqrt(lambda) h| (at most 4x their 99.9th
/// percentile), clamped to +-kQuantMax.
constexpr int kChannels = 4;
/// +-4095 (13 bits): a squared difference pair fits a madd lane, and a window row of
/// up to 15 pixels sums to < 2^31 in int32; steps of 1/4095 of the exemplars' range.
constexpr int kQuantMax = 4095;

/// Rounded, clamped v * scale (NaN: 0).
inline int16_t quantize(float v, float scale) {
    const float q = v * scale;
    if (!(q > -float(kQuantMax))) return int16_t(q == q ? -kQuantMax : 0);
    if (q >= float(kQuantMax)) return int16_t(kQuantMax);
    return int16_t(int(q + (q >= 0.f ? 0.5f : -0.5f)));
}

/// A window centre in one exemplar (e = -1: none), packed in 4 bytes: the match fields
/// and the k-NN tables are read at random, so their size is cache misses (a k = 8 list
/// is 32 bytes instead of 64). Limits: at most 127 exemplars, sides <= 4096.
struct Match {
    int32_t e : 8;
    uint32_t x : 12;
    uint32_t y : 12;
    Match() : e(-1), x(0), y(0) {}
    bool operator==(const Match& o) const { return e == o.e && x == o.x && y == o.y; }
};
static_assert(sizeof(Match) == 4, "Match is packed in 4 bytes");

/// One exemplar's k-NN table: W*H*k Matches, k per texel.
using KnnTable = std::vector<Match>;
constexpr int kMaxExemplars = 127;
constexpr int kMaxExemplarSide = 4096;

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
    std::vector<int16_t> q;        ///< data quantized with the library's scales (quantizeLibrary)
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
    std::vector<KnnTable> knn;             ///< per exemplar, W*H*k
    double gradientSpread = 0;             ///< 1.4826*MAD of gx, gy pooled over valid texels
    float gradScale = 1, heightScale = 1;  ///< quantization: integer = value * scale (gx, gy / channel 2)

    Match randomCentre(Rng& rng) const;
    const Match* neighbours(const Match& m) const {
        return knn[m.e].data() + (size_t(m.y) * ex[m.e].W + m.x) * k;
    }
    const int16_t* window(const Match& m) const {
        const ExemplarLevel& L = ex[m.e];
        return L.q.data() + (size_t(m.y - r) * L.W + (m.x - r)) * kChannels;
    }
    size_t stride(int e) const { return size_t(ex[e].W) * kChannels; }
};

/// The input at one level. Window centres lie at least r pixels inside the image
/// (full windows only, like the exemplars'); every pixel is covered by some window.
struct TargetLevel {
    int W = 0, H = 0, r = 2;
    std::vector<int16_t> q;            ///< H*W*kChannels, quantized with the library's scales;
                                       ///< channel 2 = sqrt(lambda) * current height
    std::vector<int32_t> centres;      ///< y*W+x of window centres, row-major
    std::vector<int32_t> rowStart;     ///< size H+1: centres of row y are [rowStart[y], rowStart[y+1])
    std::vector<int32_t> centreAt;     ///< W*H -> index into centres or -1
    const int16_t* window(int centre) const {
        const int c = centres[centre], x = c % W, y = c / W;
        return q.data() + (size_t(y - r) * W + (x - r)) * kChannels;
    }
    size_t stride() const { return size_t(W) * kChannels; }
};

/// Weights turning integer squared differences back into squared values: the
/// gradient pair by 1 / gradScale^2, the height channel by hw / heightScale^2 (hw 0 or 1).
struct DistanceWeights {
    float g = 1, h = 1;
    DistanceWeights(const PatchLibrary& lib, bool useHeight)
        : g(1.f / (lib.gradScale * lib.gradScale)), h(useHeight ? 1.f / (lib.heightScale * lib.heightScale) : 0.f) {}
};

/// Squared window distance of Eq. 1 (in value units, from the quantized channels);
/// stops early (returning a value >= bound) once the partial sum reaches bound.
inline float windowDistance(const int16_t* t, size_t ts, const int16_t* e, size_t es, int w, const DistanceWeights& wt,
                            float bound) {
#if defined(__SSE2__)
    // per pixel pair, madd gives [gx^2 + gy^2, h^2, gx^2 + gy^2, h^2] of the differences
    const __m128 wv = _mm_setr_ps(wt.g, wt.h, wt.g, wt.h);
    __m128 acc = _mm_setzero_ps();
    float sum = 0;
    for (int j = 0; j < w; ++j) {
        const int16_t* p = t + j * ts;
        const int16_t* q = e + j * es;
        __m128i s = _mm_setzero_si128();
        int i = 0;
        for (; i + 2 <= w; i += 2) {
            const __m128i d = _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + i * kChannels)),
                                            _mm_loadu_si128(reinterpret_cast<const __m128i*>(q + i * kChannels)));
            s = _mm_add_epi32(s, _mm_madd_epi16(d, d));
        }
        if (i < w) {
            const __m128i d = _mm_sub_epi16(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + i * kChannels)),
                                            _mm_loadl_epi64(reinterpret_cast<const __m128i*>(q + i * kChannels)));
            s = _mm_add_epi32(s, _mm_madd_epi16(d, d));
        }
        acc = _mm_add_ps(acc, _mm_mul_ps(_mm_cvtepi32_ps(s), wv));
        const __m128 h = _mm_add_ps(acc, _mm_movehl_ps(acc, acc));
        sum = _mm_cvtss_f32(_mm_add_ss(h, _mm_shuffle_ps(h, h, 1)));
        if (sum >= bound) return sum;
    }
    return sum;
#else
    float sum = 0;
    for (int j = 0; j < w; ++j) {
        const int16_t* p = t + j * ts;
        const int16_t* q = e + j * es;
        int32_t g = 0, h = 0;
        for (int i = 0; i < w * kChannels; i += kChannels) {
            const int32_t d0 = p[i] - q[i], d1 = p[i + 1] - q[i + 1], d2 = p[i + 2] - q[i + 2];
            g += d0 * d0 + d1 * d1;
            h += d2 * d2;
        }
        sum += float(g) * wt.g + float(h) * wt.h;
        if (sum >= bound) return sum;
    }
    return sum;
#endif
}

/// Fills every exemplar's q from its data, with scales from the level's largest values
/// (call after building the level and after the gradients change, e.g. relighting).
void quantizeLibrary(PatchLibrary& lib);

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
