#include "wrinkle/capture/temporal_filter.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <vector>

#include "wrinkle/error.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define WRINKLE_TF_AVX2 1
#include <immintrin.h>
#endif

namespace wrinkle {

TemporalDepthFilter::TemporalDepthFilter(const TemporalFilterOptions& o) : opt_(o) {
    if (o.frames < 1) throw InvalidInputError("temporal filter: frames must be >= 1");
    if (!(o.decay > 0)) throw InvalidInputError("temporal filter: decay must be > 0");
    if (o.frames > 64) throw InvalidInputError("temporal filter: at most 64 frames");
}

void TemporalDepthFilter::add(const cv::Mat& depth, const cv::Rect& keepIn) {
    if (depth.empty() || depth.type() != CV_32FC1)
        throw InvalidInputError("temporal filter: depth must be a non-empty CV_32FC1 image");
    if (static_cast<int>(ring_.size()) != opt_.frames) ring_.assign(opt_.frames, cv::Mat()), count_ = 0;
    if (static_cast<int>(kept_.size()) != opt_.frames) kept_.assign(opt_.frames, cv::Rect());
    if (count_ > 0 && age(0).size() != depth.size()) count_ = 0;
    head_ = (head_ + 1) % static_cast<int>(ring_.size());
    const cv::Rect all(0, 0, depth.cols, depth.rows);
    const cv::Rect keep = keepIn.area() > 0 ? (keepIn & all) : all;
    if (keep == all) {
        depth.copyTo(ring_[head_]);  // reuses the slot's buffer
    } else {
        ring_[head_].create(depth.size(), CV_32FC1);
        depth(keep).copyTo(ring_[head_](keep));
    }
    kept_[head_] = keep;
    count_ = std::min(count_ + 1, opt_.frames);
}

namespace {

#ifdef WRINKLE_TF_AVX2
// AVX2 bodies of accumulateAge and finishRow, eight pixels at a time, chosen at run time (the
// library is built for the baseline x86-64 ISA). The same IEEE single-precision operations as
// the SSE2 and scalar code, lane by lane (no FMA: a product and a sum, each rounded), so the
// same bits. They return the pixels done; the callers finish the row.
const bool kHaveAvx2 = __builtin_cpu_supports("avx2");

__attribute__((target("avx2"))) int accumulateAgeAvx2(const float* za, const float* ref, float w, float gate, int width,
                                                      float* sw, float* sz) {
    const __m256 wv = _mm256_set1_ps(w), gv = _mm256_set1_ps(gate), zero = _mm256_setzero_ps();
    const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    int x = 0;
    for (; x + 8 <= width; x += 8) {
        const __m256 z = _mm256_loadu_ps(za + x);
        const __m256 d = _mm256_and_ps(_mm256_sub_ps(z, _mm256_loadu_ps(ref + x)), absMask);
        const __m256 ok = _mm256_and_ps(_mm256_cmp_ps(z, zero, _CMP_GT_OQ), _mm256_cmp_ps(d, gv, _CMP_LE_OQ));
        _mm256_storeu_ps(sw + x, _mm256_add_ps(_mm256_loadu_ps(sw + x), _mm256_and_ps(ok, wv)));
        _mm256_storeu_ps(sz + x, _mm256_add_ps(_mm256_loadu_ps(sz + x), _mm256_and_ps(ok, _mm256_mul_ps(wv, z))));
    }
    return x;
}

__attribute__((target("avx2"))) int finishRowAvx2(const float* z0, const float* sw, const float* sz, int width, float* out) {
    const __m256 zero = _mm256_setzero_ps();
    int x = 0;
    for (; x + 8 <= width; x += 8) {
        const __m256 w = _mm256_loadu_ps(sw + x);
        const __m256 ok = _mm256_and_ps(_mm256_cmp_ps(_mm256_loadu_ps(z0 + x), zero, _CMP_GT_OQ), _mm256_cmp_ps(w, zero, _CMP_GT_OQ));
        _mm256_storeu_ps(out + x, _mm256_and_ps(ok, _mm256_div_ps(_mm256_loadu_ps(sz + x), w)));  // 0 / 0 lanes are masked
    }
    return x;
}

// smoothRow's body, eight pixels at a time (see there).
__attribute__((target("avx2"))) int smoothRowAvx2(const float* const* za, const float* wts, int n, float gate, int width,
                                                  float* out) {
    const __m256 gv = _mm256_set1_ps(gate), zero = _mm256_setzero_ps();
    const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    int x = 0;
    for (; x + 8 <= width; x += 8) {
        const __m256 ref = _mm256_loadu_ps(za[0] + x);
        __m256 sw = zero, sz = zero;
        for (int a = 0; a < n; ++a) {
            const __m256 wv = _mm256_set1_ps(wts[a]), z = _mm256_loadu_ps(za[a] + x);
            const __m256 d = _mm256_and_ps(_mm256_sub_ps(z, ref), absMask);
            const __m256 ok = _mm256_and_ps(_mm256_cmp_ps(z, zero, _CMP_GT_OQ), _mm256_cmp_ps(d, gv, _CMP_LE_OQ));
            sw = _mm256_add_ps(sw, _mm256_and_ps(ok, wv));
            sz = _mm256_add_ps(sz, _mm256_and_ps(ok, _mm256_mul_ps(wv, z)));
        }
        const __m256 ok = _mm256_and_ps(_mm256_cmp_ps(ref, zero, _CMP_GT_OQ), _mm256_cmp_ps(sw, zero, _CMP_GT_OQ));
        _mm256_storeu_ps(out + x, _mm256_and_ps(ok, _mm256_div_ps(sz, sw)));  // 0 / 0 lanes are masked
    }
    return x;
}
#endif

// A whole row with every age in the same pass (the row lies inside every age's kept region):
// per pixel the sums of accumulateAge over the ages in the same order, then finishRow's
// quotient, so the same bits, with the sums in registers instead of two row buffers read and
// written once per age. za[a]: the row of age a at the region's first column.
void smoothRow(const float* const* za, const float* wts, int n, float gate, int width, float* out) {
    int x = 0;
#ifdef WRINKLE_TF_AVX2
    if (kHaveAvx2) x = smoothRowAvx2(za, wts, n, gate, width, out);
#endif
#if defined(__SSE2__)
    const __m128 gv = _mm_set1_ps(gate), zero = _mm_setzero_ps();
    const __m128 absMask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    for (; x + 4 <= width; x += 4) {
        const __m128 ref = _mm_loadu_ps(za[0] + x);
        __m128 sw = zero, sz = zero;
        for (int a = 0; a < n; ++a) {
            const __m128 wv = _mm_set1_ps(wts[a]), z = _mm_loadu_ps(za[a] + x);
            const __m128 d = _mm_and_ps(_mm_sub_ps(z, ref), absMask);
            const __m128 ok = _mm_and_ps(_mm_cmpgt_ps(z, zero), _mm_cmple_ps(d, gv));
            sw = _mm_add_ps(sw, _mm_and_ps(ok, wv));
            sz = _mm_add_ps(sz, _mm_and_ps(ok, _mm_mul_ps(wv, z)));
        }
        const __m128 ok = _mm_and_ps(_mm_cmpgt_ps(ref, zero), _mm_cmpgt_ps(sw, zero));
        _mm_storeu_ps(out + x, _mm_and_ps(ok, _mm_div_ps(sz, sw)));
    }
#endif
    for (; x < width; ++x) {
        const float ref = za[0][x];
        float sw = 0, sz = 0;
        for (int a = 0; a < n; ++a) {
            const float z = za[a][x];
            if (z > 0 && std::abs(z - ref) <= gate) sw += wts[a], sz += wts[a] * z;
        }
        out[x] = ref > 0 && sw > 0 ? sz / sw : 0.f;
    }
}

// One age of a row: sw += w, sz += w z where z > 0 and |z - ref| <= gate (false for NaN and
// Inf). AVX2 eight or SSE2 four pixels at a time (IEEE single precision like the scalar code:
// the same sums).
void accumulateAge(const float* za, const float* ref, float w, float gate, int width, float* sw, float* sz) {
    int x = 0;
#ifdef WRINKLE_TF_AVX2
    if (kHaveAvx2) x = accumulateAgeAvx2(za, ref, w, gate, width, sw, sz);
#endif
#if defined(__SSE2__)
    const __m128 wv = _mm_set1_ps(w), gv = _mm_set1_ps(gate), zero = _mm_setzero_ps();
    const __m128 absMask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    for (; x + 4 <= width; x += 4) {
        const __m128 z = _mm_loadu_ps(za + x);
        const __m128 d = _mm_and_ps(_mm_sub_ps(z, _mm_loadu_ps(ref + x)), absMask);
        const __m128 ok = _mm_and_ps(_mm_cmpgt_ps(z, zero), _mm_cmple_ps(d, gv));
        _mm_storeu_ps(sw + x, _mm_add_ps(_mm_loadu_ps(sw + x), _mm_and_ps(ok, wv)));
        _mm_storeu_ps(sz + x, _mm_add_ps(_mm_loadu_ps(sz + x), _mm_and_ps(ok, _mm_mul_ps(wv, z))));
    }
#endif
    for (; x < width; ++x) {
        const float z = za[x];
        if (z > 0 && std::abs(z - ref[x]) <= gate) sw[x] += w, sz[x] += w * z;
    }
}

// out = sz / sw where the newest frame is valid and some weight was found, else 0.
void finishRow(const float* z0, const float* sw, const float* sz, int width, float* out) {
    int x = 0;
#ifdef WRINKLE_TF_AVX2
    if (kHaveAvx2) x = finishRowAvx2(z0, sw, sz, width, out);
#endif
#if defined(__SSE2__)
    const __m128 zero = _mm_setzero_ps();
    for (; x + 4 <= width; x += 4) {
        const __m128 w = _mm_loadu_ps(sw + x);
        const __m128 ok = _mm_and_ps(_mm_cmpgt_ps(_mm_loadu_ps(z0 + x), zero), _mm_cmpgt_ps(w, zero));
        _mm_storeu_ps(out + x, _mm_and_ps(ok, _mm_div_ps(_mm_loadu_ps(sz + x), w)));  // 0 / 0 lanes are masked
    }
#endif
    for (; x < width; ++x) out[x] = z0[x] > 0 && sw[x] > 0 ? sz[x] / sw[x] : 0.f;
}

}  // namespace

// Writes the smoothed pixels of `roi` into out at (x - ox, y - oy). Without fillHoles a row
// is done one age at a time over the whole row (accumulateAge: the same sums in the same
// order as pixel by pixel, so the same result, four pixels at a time).
void TemporalDepthFilter::smooth(const cv::Rect& roi, cv::Mat& out, int ox, int oy) const {
    const int n = count_;
    float wts[64];
    for (int a = 0; a < n && a < 64; ++a) wts[a] = static_cast<float>(std::pow(opt_.decay, a));
    const float gate = opt_.maxDeviation > 0 ? static_cast<float>(opt_.maxDeviation) : 1e30f;
    const float* rows[64];
    std::vector<float> sumW(opt_.fillHoles ? 0 : roi.width), sumZ(sumW.size());
    for (int y = roi.y; y < roi.y + roi.height; ++y) {
        for (int a = 0; a < n; ++a) rows[a] = age(a).ptr<float>(y);
        float* o = out.ptr<float>(y - oy) - ox;
        if (!opt_.fillHoles) {
            const float* z0 = rows[0] + roi.x;
            bool inside = true;  // the row lies in every age's kept region: all ages in one pass
            for (int a = 0; a < n && inside; ++a) {
                const cv::Rect& k = keptAt(a);
                inside = y >= k.y && y < k.y + k.height && roi.x >= k.x && roi.x + roi.width <= k.x + k.width;
            }
            if (inside) {
                const float* za[64];
                for (int a = 0; a < n; ++a) za[a] = rows[a] + roi.x;
                smoothRow(za, wts, n, gate, roi.width, o + roi.x);
                continue;
            }
            std::fill(sumW.begin(), sumW.end(), 0.f);
            std::fill(sumZ.begin(), sumZ.end(), 0.f);
            for (int a = 0; a < n; ++a) {  // an older frame counts inside the region it kept only
                const cv::Rect& k = keptAt(a);
                if (y < k.y || y >= k.y + k.height) continue;
                const int x0 = std::max(roi.x, k.x), x1 = std::min(roi.x + roi.width, k.x + k.width);
                if (x1 > x0)
                    accumulateAge(rows[a] + x0, z0 + (x0 - roi.x), wts[a], gate, x1 - x0, sumW.data() + (x0 - roi.x),
                                  sumZ.data() + (x0 - roi.x));
            }
            finishRow(z0, sumW.data(), sumZ.data(), roi.width, o + roi.x);
            continue;
        }
        for (int x = roi.x; x < roi.x + roi.width; ++x) {
            const float z0 = rows[0][x];
            float ref = z0;
            if (!(z0 > 0)) {
                o[x] = 0;
                ref = 0;
                for (int a = 1; a < n && ref == 0; ++a)
                    if (keptAt(a).contains(cv::Point(x, y)) && rows[a][x] > 0) ref = rows[a][x];
                if (ref == 0) continue;
            }
            float sw = 0, sz = 0;
            for (int a = 0; a < n; ++a) {
                if (!keptAt(a).contains(cv::Point(x, y))) continue;
                const float z = rows[a][x];
                if (z > 0 && std::abs(z - ref) <= gate) sw += wts[a], sz += wts[a] * z;
            }
            o[x] = sw > 0 ? sz / sw : 0.f;
        }
    }
}

cv::Mat TemporalDepthFilter::push(const cv::Mat& depth, const cv::Rect& roiIn) {
    add(depth);
    cv::Mat out = age(0).clone();
    const cv::Rect all(0, 0, depth.cols, depth.rows);
    const cv::Rect roi = roiIn.area() > 0 ? (roiIn & all) : all;
    if (count_ > 1 && opt_.frames <= 64) smooth(roi, out, 0, 0);
    return bilateral(out);
}

cv::Mat TemporalDepthFilter::pushCropped(const cv::Mat& depth, const cv::Rect& roiIn) {
    const cv::Rect all(0, 0, depth.cols, depth.rows);
    const cv::Rect roi = roiIn.area() > 0 ? (roiIn & all) : all;
    const int m = kCroppedKeepMarginPx;
    add(depth, roiIn.area() > 0 ? cv::Rect(roi.x - m, roi.y - m, roi.width + 2 * m, roi.height + 2 * m) : cv::Rect());
    cv::Mat out;
    if (count_ > 1 && opt_.frames <= 64) {
        out.create(roi.size(), CV_32F);
        smooth(roi, out, roi.x, roi.y);
    } else {
        out = age(0)(roi).clone();
    }
    return bilateral(out);
}

cv::Mat TemporalDepthFilter::bilateral(const cv::Mat& out) const {
    if (!(opt_.bilateralSigmaSpace > 0)) return out;
    cv::Mat f;
    const int d = static_cast<int>(std::ceil(2 * opt_.bilateralSigmaSpace)) * 2 + 1;
    cv::bilateralFilter(out, f, d, opt_.bilateralSigmaDepth, opt_.bilateralSigmaSpace);
    f.setTo(0, out <= 0);  // keep holes holes
    return f;
}

}  // namespace wrinkle
