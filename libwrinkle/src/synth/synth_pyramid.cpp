// Exemplar libraries per pyramid level, the input's target per level and the k-NN
// tables (the pyramid role of the synthesizer, detail_synthesizer.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "detail/fs_query.hpp"
#include "detail_robust_spread.hpp"
#include "synth/detail_synthesizer.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

using namespace synth_detail;
using detail::robustSpread;  // 1.4826 * MAD (at most ~1M samples, strided)

namespace synth_detail {

cv::Mat downsample(const cv::Mat& m, int level) {
    if (level == 0) return m.clone();
    const double f = std::ldexp(1.0, -level);
    cv::Mat out;
    cv::resize(m, out, cv::Size(std::max(1, int(std::lround(m.cols * f))), std::max(1, int(std::lround(m.rows * f)))),
               0, 0, cv::INTER_AREA);
    return out;
}

// A plane of an exemplar resampled to a library level (factor f = 0.5^level * pitch);
// derivative planes are divided by f (per larger pixel).
cv::Mat toLevel(const cv::Mat& plane, double f, bool derivative) {
    if (std::fabs(f - 1.0) <= 1e-6) return plane;
    const cv::Size sz(std::max(1, int(std::lround(plane.cols * f))), std::max(1, int(std::lround(plane.rows * f))));
    cv::Mat out;
    cv::resize(plane, out, sz, 0, 0, f < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    if (derivative) out /= f;
    return out;
}

// Appends gx, gy of about 4k valid texels of one exemplar level (strided) for the
// gradient spread of contrast normalization: 1.4826 MAD to about 1 %, where all
// texels made the median selection most of a relit set's preparation.
void spreadSamples(const ExemplarLevel& L, std::vector<float>& samples) {
    const size_t n = size_t(L.W) * L.H, stride = std::max<size_t>(1, n / 4096);
    for (size_t i = 0; i < n; i += stride)
        if (L.texel[i]) {
            samples.push_back(L.data[i * kChannels]);
            samples.push_back(L.data[i * kChannels + 1]);
        }
}


// Builds the target of one level (window centres near the mask, full windows only).
void buildTarget(Level& L, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask, const PatchLibrary& lib,
                 bool normalize) {
    TargetLevel& t = L.t;
    t.W = gx.cols; t.H = gx.rows; t.r = lib.r;
    L.mask = mask;
    cv::Mat centresMask;
    cv::dilate(mask, centresMask, cv::Mat::ones(2 * t.r + 1, 2 * t.r + 1, CV_8U));
    // a masked pixel near the border is covered by the nearest interior window
    cv::Mat inner = cv::Mat::zeros(mask.size(), CV_8U);
    if (t.W > 2 * t.r && t.H > 2 * t.r) inner(cv::Rect(t.r, t.r, t.W - 2 * t.r, t.H - 2 * t.r)).setTo(255);
    cv::Mat border;
    cv::bitwise_and(centresMask, ~inner, border);
    cv::bitwise_and(centresMask, inner, centresMask);
    for (int y = 0; y < t.H; ++y)
        for (int x = 0; x < t.W; ++x)
            if (border.at<uchar>(y, x))
                centresMask.at<uchar>(std::clamp(y, t.r, t.H - 1 - t.r), std::clamp(x, t.r, t.W - 1 - t.r)) = 255;
    t.centres.clear();
    t.rowStart.assign(size_t(t.H) + 1, 0);
    t.centreAt.assign(size_t(t.W) * t.H, -1);
    std::vector<float> samples;
    // the input's spread from at most ~64k pixels (strided; the median selection over a
    // whole 512^2 input cost 10 ms, the spread moves by well under 1 %)
    const int sampleStride = std::max(1, t.W * t.H / 65536);
    for (int y = 0; y < t.H; ++y) {
        t.rowStart[y] = int(t.centres.size());
        for (int x = 0; x < t.W; ++x) {
            if (centresMask.at<uchar>(y, x)) {
                t.centreAt[size_t(y) * t.W + x] = int(t.centres.size());
                t.centres.push_back(y * t.W + x);
            }
            if (mask.at<uchar>(y, x) && (y * t.W + x) % sampleStride == 0) {
                samples.push_back(gx.at<float>(y, x));
                samples.push_back(gy.at<float>(y, x));
            }
        }
    }
    t.rowStart[t.H] = int(t.centres.size());
    L.contrast = 1.0;
    if (normalize) {
        const double s = robustSpread(std::move(samples));
        if (s > 1e-12 && lib.gradientSpread > 0) L.contrast = lib.gradientSpread / s;
    }
    t.q.assign(size_t(t.W) * t.H * kChannels, 0);
    const float c = float(L.contrast);
    for (int y = 0; y < t.H; ++y) {
        const float *a = gx.ptr<float>(y), *b = gy.ptr<float>(y);
        int16_t* d = &t.q[size_t(y) * t.W * kChannels];
        for (int x = 0; x < t.W; ++x, d += kChannels) {
            d[0] = quantize(c * a[x], lib.gradScale);
            d[1] = quantize(c * b[x], lib.gradScale);
        }
    }
}


}  // namespace synth_detail

void Synthesizer::Impl::prepare(const ExemplarSet& set, bool gradientsFinal) {
    const auto t0 = Clock::now();
    const SynthOptions& options = opt;
    libs.clear();
    normalGrad.clear();
    const int w = options.patchSize;
    for (int level = 0; level < options.pyramidLevels; ++level) {
        PatchLibrary lib;
        lib.w = w;
        lib.r = w / 2;
        lib.sqrtLambda = float(std::sqrt(options.lambda));
        std::vector<float> samples;
        for (const Exemplar& ex : set.exemplars) {
            cv::Mat valid;
            ex.validMask().convertTo(valid, CV_32F, 1.0 / 255.0);
            const double f = std::ldexp(1.0, -level) * ex.mmPerPixel / exMm;  // resample to the set's common pitch
            const cv::Mat gx = toLevel(ex.gx, f, true), gy = toLevel(ex.gy, f, true), h = toLevel(ex.h, f, false);
            valid = toLevel(valid, f, false);
            cv::Mat v8;
            cv::compare(valid, 0.999, v8, cv::CMP_GE);
            addExemplar(lib, gx, gy, h, v8);
            spreadSamples(lib.ex.back(), samples);
        }
        if (lib.cum.back() == 0) {
            if (level == 0) throw InvalidInputError("synthesize: no exemplar has a valid " + std::to_string(w) + "x" +
                                                    std::to_string(w) + " window");
            break;  // exemplars too small for this level: fewer levels
        }
        lib.gradientSpread = robustSpread(std::move(samples));
        if (gradientsFinal) quantizeLibrary(lib);
        libs.push_back(std::move(lib));
    }
    if (gradientsFinal) buildKnnTables();
    prepared = true;
    prepSeconds = since(t0);
}

void Synthesizer::Impl::buildKnnTables() {
    const SynthOptions& options = opt;
    if (options.engine != NnEngine::PatchMatch || options.enrichmentK <= 0) return;
    for (size_t level = 0; level < libs.size(); ++level) {
        std::string cache;
        if (options.cacheKnn && !set.folder.empty() && detail::isDirectory(set.folder)) {
            char name[96];
            std::snprintf(name, sizeof name, "cache_knn_%016llx_k%d.bin",
                          static_cast<unsigned long long>(libraryHash(libs[level])), options.enrichmentK);
            cache = (std::filesystem::path(set.folder) / name).string();
        }
        buildKnn(libs[level], options.enrichmentK, options.threads, mixSeed(options.seed, level, 0xC0FFEE), cache);
    }
}

void Synthesizer::Impl::prepareFor(const Light* light) {
    if (!light) {
        if (!prepared) {
            prepare(set);
            if (set.gradientKind != GradientKind::Unknown) {  // declared (manifest "gradientKind")
                gradModel = isHeightKind(set.gradientKind) ? kHeight : kTexture;
            } else {
                // undeclared: height-gradient exemplars (G_e = Sobel(H_e)) have a known operator
                const Exemplar& e = set.exemplars.front();
                cv::Mat sx, sy;
                sobelGradient(e.h, sx, sy);
                const double c = sx.dot(e.gx) + sy.dot(e.gy);
                const double n = std::sqrt((sx.dot(sx) + sy.dot(sy)) * (e.gx.dot(e.gx) + e.gy.dot(e.gy)));
                gradModel = n > 0 && c / n > 0.99 ? kHeight : kTexture;
            }
        }
        return;
    }
    if (prepared && gradModel == kRelit && (preparedLight.direction - light->direction).norm() < 1e-9 &&
        preparedLight.ambient == light->ambient)
        return;
    const auto t0 = Clock::now();
    if (normalGrad.empty()) {  // first light: the light-independent pyramid (heights, masks, windows)
        prepare(set, false);
        buildNormalGradients();
    }
    relight(*light);
    buildKnnTables();  // light-dependent; cached beside the set by content hash
    prepSeconds = since(t0);
}

}  // namespace wrinkle
