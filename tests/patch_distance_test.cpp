// The window distance the M-step searches use (synth/detail_patches.hpp): 16-bit
// channels scaled per library level, squared differences back in value units. It
// must match the float distance of Eq. 1 closely, drop the height term when asked,
// stop early only past the bound, and never overflow at the largest window.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>

#include "synth/detail_patches.hpp"

using namespace wrinkle::synth_detail;

namespace {

// w x w windows of random channels (gx, gy spread 1, heights spread 0.5, pad 0),
// as floats and quantized with the scales quantizeLibrary would pick.
struct Windows {
    int w = 5;
    std::vector<float> a, b;
    std::vector<int16_t> qa, qb;
    PatchLibrary lib;
};

Windows makeWindows(int w, unsigned seed, double heightSpread = 0.5) {
    Windows r;
    r.w = w;
    cv::RNG rng(seed);
    const size_t n = size_t(w) * w * kChannels;
    for (auto* v : {&r.a, &r.b}) {
        v->resize(n);
        for (size_t i = 0; i < n; i += kChannels) {
            (*v)[i] = float(rng.gaussian(1.0));
            (*v)[i + 1] = float(rng.gaussian(1.0));
            (*v)[i + 2] = float(rng.gaussian(heightSpread));
            (*v)[i + 3] = 0.f;
        }
    }
    // one exemplar holding both windows, so the library's scales cover them
    ExemplarLevel L;
    L.W = w;
    L.H = 2 * w;
    L.data = r.a;
    L.data.insert(L.data.end(), r.b.begin(), r.b.end());
    r.lib.ex.push_back(L);
    quantizeLibrary(r.lib);
    r.qa.assign(r.lib.ex[0].q.begin(), r.lib.ex[0].q.begin() + long(n));
    r.qb.assign(r.lib.ex[0].q.begin() + long(n), r.lib.ex[0].q.end());
    return r;
}

double floatDistance(const Windows& r, bool useHeight) {
    double s = 0;
    for (size_t i = 0; i < r.a.size(); i += kChannels) {
        const double d0 = r.a[i] - r.b[i], d1 = r.a[i + 1] - r.b[i + 1], d2 = r.a[i + 2] - r.b[i + 2];
        s += d0 * d0 + d1 * d1 + (useHeight ? d2 * d2 : 0.0);
    }
    return s;
}

float quantizedDistance(const Windows& r, bool useHeight, float bound = std::numeric_limits<float>::infinity()) {
    const size_t stride = size_t(r.w) * kChannels;
    return windowDistance(r.qa.data(), stride, r.qb.data(), stride, r.w, DistanceWeights(r.lib, useHeight), bound);
}

}  // namespace

TEST(PatchDistance, QuantizeRoundsClampsAndZeroesNaN) {
    EXPECT_EQ(quantize(0.f, 100.f), 0);
    EXPECT_EQ(quantize(0.126f, 100.f), 13);
    EXPECT_EQ(quantize(-0.126f, 100.f), -13);
    EXPECT_EQ(quantize(1e6f, 1.f), kQuantMax);
    EXPECT_EQ(quantize(-1e6f, 1.f), -kQuantMax);
    EXPECT_EQ(quantize(std::numeric_limits<float>::infinity(), 1.f), kQuantMax);
    EXPECT_EQ(quantize(std::nanf(""), 1.f), 0);
}

TEST(PatchDistance, MatchesTheFloatDistanceForEveryWindowSize) {
    for (int w : {3, 5, 7, 15}) {
        double worst = 0;
        for (unsigned seed = 1; seed <= 20; ++seed) {
            const Windows r = makeWindows(w, seed);
            for (bool useHeight : {true, false}) {
                const double f = floatDistance(r, useHeight), q = quantizedDistance(r, useHeight);
                ASSERT_GT(f, 0);
                worst = std::max(worst, std::fabs(q - f) / f);
            }
        }
        // steps of 1/4095 of the largest |value| (about 4 spreads here): well under 1 %
        EXPECT_LT(worst, 2e-3) << "w = " << w;
    }
}

TEST(PatchDistance, HeightTermIsDroppedWhenAsked) {
    const Windows r = makeWindows(5, 7, 1.5);
    const double withH = floatDistance(r, true), without = floatDistance(r, false);
    ASSERT_GT(withH - without, 0.1 * withH);  // the height term is a real share here
    EXPECT_NEAR(quantizedDistance(r, false), without, 2e-3 * without);
    EXPECT_NEAR(quantizedDistance(r, true), withH, 2e-3 * withH);
}

TEST(PatchDistance, StopsEarlyOnlyPastTheBound) {
    const Windows r = makeWindows(5, 11);
    const float full = quantizedDistance(r, true);
    // a bound above the distance: the exact value
    EXPECT_FLOAT_EQ(quantizedDistance(r, true, full * 1.01f), full);
    // a bound below it: some partial sum >= the bound, never more than the full value
    for (float f : {0.01f, 0.3f, 0.7f, 0.99f}) {
        const float d = quantizedDistance(r, true, f * full);
        EXPECT_GE(d, f * full);
        EXPECT_LE(d, full * (1 + 1e-6f));
    }
}

TEST(PatchDistance, LargestWindowAtFullScaleDoesNotOverflow) {
    // every difference at +-2 kQuantMax, 15 x 15 pixels: the int32 row sums must hold
    const int w = 15;
    const size_t n = size_t(w) * w * kChannels;
    std::vector<int16_t> a(n, int16_t(kQuantMax)), b(n, int16_t(-kQuantMax));
    for (size_t i = 3; i < n; i += kChannels) a[i] = b[i] = 0;
    PatchLibrary lib;  // scales 1: distances in integer units
    const double d = 2.0 * kQuantMax;
    const double expected = double(w) * w * 3 * d * d;
    const float got = windowDistance(a.data(), size_t(w) * kChannels, b.data(), size_t(w) * kChannels, w,
                                     DistanceWeights(lib, true), std::numeric_limits<float>::infinity());
    EXPECT_NEAR(got, expected, 1e-6 * expected);
}

TEST(PatchDistance, AHotPixelDoesNotCoarsenTheOtherTexels) {
    // a library of 400 random texels plus one gradient 500x their spread (a specular hot
    // pixel): the scale follows the 99.9th percentile, so ordinary windows keep their
    // precision and only the outlier clamps
    const Windows r = makeWindows(5, 21);
    PatchLibrary lib = r.lib;
    ExemplarLevel big;
    big.W = 20;
    big.H = 20;
    cv::RNG rng(5);
    big.data.resize(size_t(big.W) * big.H * kChannels, 0.f);
    for (size_t i = 0; i < big.data.size(); i += kChannels) {
        big.data[i] = float(rng.gaussian(1.0));
        big.data[i + 1] = float(rng.gaussian(1.0));
        big.data[i + 2] = float(rng.gaussian(0.5));
    }
    big.data[40] = 500.f;
    lib.ex.push_back(big);
    quantizeLibrary(lib);
    EXPECT_GT(lib.gradScale, float(kQuantMax) / 20.f);  // from the bulk, not from the 500
    EXPECT_EQ(lib.ex[1].q[40], kQuantMax);             // the outlier clamps
    const size_t n = size_t(r.w) * r.w * kChannels, stride = size_t(r.w) * kChannels;
    const std::vector<int16_t> qa(lib.ex[0].q.begin(), lib.ex[0].q.begin() + long(n)),
        qb(lib.ex[0].q.begin() + long(n), lib.ex[0].q.end());
    const double f = floatDistance(r, true);
    const float q = windowDistance(qa.data(), stride, qb.data(), stride, r.w, DistanceWeights(lib, true),
                                   std::numeric_limits<float>::infinity());
    EXPECT_NEAR(q, f, 2e-3 * f);
}
