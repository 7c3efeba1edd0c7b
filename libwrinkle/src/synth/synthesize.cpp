// Gradient-domain texture optimization, paper 3.3 Eq. 1 (EM after Kwatra et al.
// 2005 with the paper's changes), coarse to fine over a pyramid.
#include "detail/fs_query.hpp"
#include "wrinkle/synth/synthesize.hpp"
#include "detail_robust_spread.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "synth/detail_patches.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

using namespace synth_detail;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

using detail::robustSpread;  // 1.4826 * MAD (at most ~1M samples, strided)

// Resize a plane by 0.5^level with area averaging.
cv::Mat downsample(const cv::Mat& m, int level) {
    if (level == 0) return m.clone();
    const double f = std::ldexp(1.0, -level);
    cv::Mat out;
    cv::resize(m, out, cv::Size(std::max(1, int(std::lround(m.cols * f))), std::max(1, int(std::lround(m.rows * f)))),
               0, 0, cv::INTER_AREA);
    return out;
}

struct Level {
    TargetLevel t;
    std::vector<Match> nnf;
    std::vector<float> dist;
    cv::Mat mask;  // unpadded CV_8U
    double contrast = 1;
};

}  // namespace

void SynthOptions::validate() const {
    auto bad = [](const std::string& m) { throw InvalidInputError("SynthOptions: " + m); };
    if (patchSize < 3 || patchSize % 2 == 0 || patchSize > 15) bad("patchSize must be odd in [3, 15]");
    if (!(lambda >= 0) || !std::isfinite(lambda)) bad("lambda must be finite and >= 0");
    if (emIterations < 0 || emIterations > 100) bad("emIterations must be in [0, 100]");
    if (pyramidLevels < 1 || pyramidLevels > 6) bad("pyramidLevels must be in [1, 6]");
    if (threads < 1 || threads > 256) bad("threads must be in [1, 256]");
    if (!(inputMmPerPixel >= 0) || !std::isfinite(inputMmPerPixel)) bad("inputMmPerPixel must be >= 0");
    if (pmIterationsFirst < 1 || pmIterationsLevel < 1 || pmIterationsEm < 1) bad("PatchMatch sweeps must be >= 1");
    if (enrichmentK < 0 || enrichmentK > 16) bad("enrichmentK must be in [0, 16]");
    if (randomCandidates < 0 || searchSteps < 0) bad("randomCandidates and searchSteps must be >= 0");
    if (!(stopTolerance >= 0)) bad("stopTolerance must be >= 0");
}

std::string SynthResult::report() const {
    std::ostringstream s;
    s.precision(3);
    s << "synth (" << engine << ", " << (route.empty() ? "texture" : route) << " route): " << windows << " windows, energy " << (energy.empty() ? 0.0 : energy.back())
      << " per window after " << energy.size() << " M-steps, contrast x" << contrastScale << ", spread x"
      << spreadScale << ", " << timeTotal << " s (prepare " << timePrepare << ", search " << timeSearch << ", vote "
      << timeVote << "; k-NN tables " << timeKnn << ")";
    if (relit) s << "; relit, " << light.report() << " (" << timeLight << " s)";
    if (operatorFitted) s << "; operator fit, explained " << explainedBefore << " -> " << explainedAfter << " (" << timeFit << " s)";
    if (fitted) s << "; gradient fit " << fitResidualBefore << " -> " << fitResidualAfter << " (" << timeFit << " s)";
    return s.str();
}

struct Synthesizer::Impl {
    SynthOptions opt;
    ExemplarSet set;                 // the caller's set (shallow copies of the planes)
    double exMm = 0.25;
    std::vector<PatchLibrary> libs;  // 0 = finest, for the prepared light
    bool prepared = false;
    Light preparedLight;
    enum GradModel { kTexture, kHeight, kRelit };
    ExemplarGradients mode = ExemplarGradients::Texture;  // the resolved route: Texture or Relit (never Auto)
    bool heightRoute = false;        // a height-gradient input: exemplar gradients = Sobel of their heights
    GradModel gradModel = kTexture;  // how the prepared exemplar gradients relate to their heights
    double prepSeconds = 0;
    // Relit sets: per level and exemplar, the level's gradients of the unit normal's three
    // components, interleaved (dx nx, dy nx, dx ny, dy ny, dx nz, dy nz per texel). Without
    // attached shadows (n . l > 0 everywhere) shading is linear in the light, so the relit
    // gradients of any light are (1 - ambient) * sum_c l_c * grad(n_c): a new light costs a
    // pass over the texels instead of a new pyramid (the per-region lights of wrinkle-synth).
    std::vector<std::vector<cv::Mat>> normalGrad;              // [level][exemplar], CV_32FC(6)
    std::vector<std::array<cv::Mat, 3>> normals;               // full resolution, per exemplar (shadow test)
    std::vector<Level> levelBuffers;                           // run()'s per-level state, reused
    GradientFitWorkspace fitWorkspace;                         // ... and the fit's planes
    std::array<cv::Mat, 3> scratch;                            // ... and run()'s finest-level temporaries

    // gradientsFinal = false: the relit path, where relight() then writes and quantizes the
    // gradients and prepareFor() builds the k-NN tables (so neither is done twice)
    void prepare(const ExemplarSet& s, bool gradientsFinal = true);
    void prepareFor(const Light* light);
    void buildKnnTables();
    void buildNormalGradients();
    void relight(const Light& light);
    SynthResult run(const cv::Mat& gradientXY, const cv::Mat& mask, const Light* light, const ProgressCallback& progress);
};

namespace {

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

}  // namespace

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

void Synthesizer::Impl::buildNormalGradients() {
    normals.assign(set.exemplars.size(), {});
    normalGrad.assign(libs.size(), std::vector<cv::Mat>(set.exemplars.size()));
    parallelFor(int(set.exemplars.size()), opt.threads, [&](int e) {
        const Exemplar& ex = set.exemplars[size_t(e)];
        cv::Mat sx, sy;
        sobelGradient(ex.h, sx, sy);  // as shadeHeight: slopes = Sobel / pitch
        const double inv = 1.0 / ex.mmPerPixel;
        sx *= inv;
        sy *= inv;
        std::array<cv::Mat, 3>& n = normals[size_t(e)];
        cv::Mat len;
        cv::sqrt(sx.mul(sx) + sy.mul(sy) + 1.0, len);
        cv::divide(1.0, len, n[2]);
        n[0] = -sx.mul(n[2]);
        n[1] = -sy.mul(n[2]);
        std::vector<cv::Mat> g(6);  // d/dx, d/dy of each component
        for (int c = 0; c < 3; ++c) sobelGradient(n[c], g[2 * c], g[2 * c + 1]);
        for (size_t level = 0; level < libs.size(); ++level) {
            const double f = std::ldexp(1.0, -int(level)) * ex.mmPerPixel / exMm;
            std::vector<cv::Mat> gl(6);
            for (int c = 0; c < 6; ++c) gl[c] = toLevel(g[c], f, true);
            cv::merge(gl, normalGrad[level][size_t(e)]);  // CV_32FC(6), continuous
        }
    });
}

void Synthesizer::Impl::relight(const Light& light) {
    const auto t0 = Clock::now();
    const Eigen::Vector3d ld = light.direction.normalized();
    const float lx = float(ld.x()), ly = float(ld.y()), lz = float(ld.z()), s = float(1.0 - light.ambient);
    const int E = int(set.exemplars.size());
    // an exemplar with attached shadow (n . l <= 0 somewhere, the clamp of the shading model)
    // is relit the direct way, shadeHeight + Sobel + resampling: the same result, slower
    std::vector<std::array<cv::Mat, 2>> direct(static_cast<size_t>(E));
    parallelFor(E, opt.threads, [&](int e) {
        const std::array<cv::Mat, 3>& n = normals[size_t(e)];
        bool shadow = false;
        for (int y = 0; y < n[0].rows && !shadow; ++y) {
            const float *a = n[0].ptr<float>(y), *b = n[1].ptr<float>(y), *c = n[2].ptr<float>(y);
            for (int x = 0; x < n[0].cols; ++x)
                if (a[x] * lx + b[x] * ly + c[x] * lz <= 0.f) { shadow = true; break; }
        }
        if (shadow) {
            const Exemplar& ex = set.exemplars[size_t(e)];
            sobelGradient(shadeHeight(ex.h, ex.mmPerPixel, light), direct[size_t(e)][0], direct[size_t(e)][1]);
        }
    });
    for (size_t level = 0; level < libs.size(); ++level) {
        PatchLibrary& lib = libs[level];
        std::vector<std::vector<float>> samples(static_cast<size_t>(E));
        parallelFor(E, opt.threads, [&](int e) {
            ExemplarLevel& L = lib.ex[size_t(e)];
            const size_t n = size_t(L.W) * L.H;
            cv::Mat dgx, dgy;
            if (!direct[size_t(e)][0].empty()) {
                const Exemplar& ex = set.exemplars[size_t(e)];
                const double f = std::ldexp(1.0, -int(level)) * ex.mmPerPixel / exMm;
                dgx = toLevel(direct[size_t(e)][0], f, true);
                dgy = toLevel(direct[size_t(e)][1], f, true);
            }
            const float* g = normalGrad[level][size_t(e)].ptr<float>();
            const float cx = s * lx, cy = s * ly, cz = s * lz;
            float* d = L.data.data();
            const uint8_t* ok = L.texel.data();
            // texels outside the exemplar's mask keep the 0 that addExemplar wrote
            if (dgx.empty()) {
                for (size_t i = 0; i < n; ++i, d += kChannels, g += 6)
                    if (ok[i]) {
                        d[0] = cx * g[0] + cy * g[2] + cz * g[4];
                        d[1] = cx * g[1] + cy * g[3] + cz * g[5];
                    }
            } else {
                const float *a = dgx.ptr<float>(), *b = dgy.ptr<float>();  // continuous (fresh resize / Sobel output)
                for (size_t i = 0; i < n; ++i, d += kChannels)
                    if (ok[i]) { d[0] = a[i]; d[1] = b[i]; }
            }
            spreadSamples(L, samples[size_t(e)]);
        });
        std::vector<float> all;
        for (const auto& v : samples) all.insert(all.end(), v.begin(), v.end());
        lib.gradientSpread = robustSpread(std::move(all));
        quantizeLibrary(lib);
    }
    preparedLight = light;
    gradModel = kRelit;
    prepSeconds = since(t0);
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

Synthesizer::Synthesizer(const ExemplarSet& set, const SynthOptions& options) : impl_(new Impl) {
    std::unique_ptr<Impl> guard(impl_);
    options.validate();
    set.validate("synthesize: exemplar set");
    Impl& I = *impl_;
    I.opt = options;
    I.set = set;
    I.exMm = set.exemplars.front().mmPerPixel;
    // The route follows the declared kinds (issue 18): a height-gradient input is matched
    // with the exemplars' own height gradients (Sobel of h, whatever the set's gx, gy are)
    I.heightRoute = isHeightKind(options.inputKind);
    if (I.heightRoute) {
        for (Exemplar& e : I.set.exemplars) sobelGradient(e.h, e.gx, e.gy);  // fresh planes: the caller's set is kept
        I.set.gradientKind = GradientKind::HeightSobel;
        I.mode = ExemplarGradients::Texture;
    } else if (options.exemplarGradients == ExemplarGradients::Auto) {
        I.mode = options.hasLight || isHeightKind(set.gradientKind) ? ExemplarGradients::Relit : ExemplarGradients::Texture;
    } else {
        I.mode = options.exemplarGradients;
        if (I.mode == ExemplarGradients::Texture && options.inputKind == GradientKind::Luminance &&
            isHeightKind(set.gradientKind))
            throw InvalidInputError("synthesize: the input is a photo (luminance gradient) but the exemplar set has height "
                                    "gradients (" + std::string(toString(set.gradientKind)) +
                                    "): its own gradients cannot match a photo; use relit exemplar gradients");
    }
    if (I.mode == ExemplarGradients::Texture) I.prepareFor(nullptr);
    else if (options.hasLight) I.prepareFor(&options.light);
    guard.release();
}

Synthesizer::~Synthesizer() { delete impl_; }
const SynthOptions& Synthesizer::options() const { return impl_->opt; }
double Synthesizer::preparationSeconds() const { return impl_->prepSeconds; }

namespace {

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

// E-step: each pixel's height = (weighted) average of the matched windows covering it.
// Per output row Y and window row offset oy, every centre of row Y - oy adds its match's
// exemplar row segment (w contiguous heights) to the row's sums: contiguous loads, no
// per-tap lookups, and rows are independent (parallel without sharing).
cv::Mat vote(const PatchLibrary& lib, Level& L, bool robust, int threads) {
    TargetLevel& t = L.t;
    cv::Mat H(t.H, t.W, CV_32F, cv::Scalar(0));
    const int r = lib.r;
    std::vector<float> weight;
    if (robust) {
        weight.resize(L.dist.size());
        for (size_t j = 0; j < weight.size(); ++j) weight[j] = float(std::pow(double(L.dist[j]) + 1e-6, -0.6));
    }
    parallelFor(t.H, threads, [&](int Y) {
        thread_local std::vector<float> sum, wsum;
        sum.assign(size_t(t.W), 0.f);
        wsum.assign(size_t(t.W), 0.f);
        for (int oy = -r; oy <= r; ++oy) {
            const int cy = Y - oy;
            if (cy < 0 || cy >= t.H) continue;
            for (int j = t.rowStart[cy]; j < t.rowStart[cy + 1]; ++j) {
                const Match& m = L.nnf[j];
                const int cx = t.centres[j] - cy * t.W;
                const float wt = robust ? weight[size_t(j)] : 1.f;
                const float* src = lib.ex[m.e].h.ptr<float>(int(m.y) + oy) + (int(m.x) - r);
                float* s = sum.data() + (cx - r);
                float* c = wsum.data() + (cx - r);
                for (int k = 0; k < 2 * r + 1; ++k) {
                    s[k] += wt * src[k];
                    c[k] += wt;
                }
            }
        }
        float* row = H.ptr<float>(Y);
        int16_t* q = &t.q[size_t(Y) * t.W * kChannels + 2];
        for (int X = 0; X < t.W; ++X, q += kChannels) {
            row[X] = wsum[size_t(X)] > 0 ? sum[size_t(X)] / wsum[size_t(X)] : 0.f;
            *q = quantize(lib.sqrtLambda * row[X], lib.heightScale);
        }
    });
    return H;
}

void setHeight(const PatchLibrary& lib, TargetLevel& t, const cv::Mat& H) {
    for (int Y = 0; Y < t.H; ++Y)
        for (int X = 0; X < t.W; ++X)
            t.q[(size_t(Y) * t.W + X) * kChannels + 2] = quantize(lib.sqrtLambda * H.at<float>(Y, X), lib.heightScale);
}

double meanOf(const std::vector<float>& d) {
    return d.empty() ? 0.0 : std::accumulate(d.begin(), d.end(), 0.0) / double(d.size());
}

}  // namespace

SynthResult Synthesizer::run(const cv::Mat& gradientXY, const cv::Mat& maskIn, const ProgressCallback& progress) {
    return impl_->run(gradientXY, maskIn, impl_->opt.hasLight ? &impl_->opt.light : nullptr, progress);
}

SynthResult Synthesizer::run(const cv::Mat& gradientXY, const cv::Mat& maskIn, const Light& light,
                             const ProgressCallback& progress) {
    if (impl_->mode != ExemplarGradients::Relit)
        throw InvalidInputError("Synthesizer::run: a light is only used with relit exemplar gradients");
    if (!light.direction.allFinite() || !(light.direction.norm() > 0) || !(light.ambient >= 0 && light.ambient < 1))
        throw InvalidInputError("Synthesizer::run: the light needs a finite nonzero direction and ambient in [0, 1)");
    return impl_->run(gradientXY, maskIn, &light, progress);
}

SynthResult Synthesizer::Impl::run(const cv::Mat& gradientIn, const cv::Mat& maskIn, const Light* givenLight,
                                   const ProgressCallback& progress) {
    const auto t0 = Clock::now();
    if (!gradientIn.empty() && gradientIn.type() != CV_32FC2)
        throw InvalidInputError("synthesize: input gradient must be CV_32FC2 (gx, gy)");
    // central differences become Sobel's values: the operator of the exemplars and the fit
    const cv::Mat gradientXY = heightRoute ? sobelEquivalent(gradientIn, opt.inputKind) : gradientIn;
    Impl& I = *this;
    const SynthOptions& o = I.opt;
    if (gradientXY.empty()) throw InvalidInputError("synthesize: empty input gradient");
    if (gradientXY.type() != CV_32FC2) throw InvalidInputError("synthesize: input gradient must be CV_32FC2 (gx, gy)");
    if (gradientXY.cols < o.patchSize || gradientXY.rows < o.patchSize)
        throw InvalidInputError("synthesize: input smaller than one " + std::to_string(o.patchSize) + "x" +
                                std::to_string(o.patchSize) + " window");
    if (!cv::checkRange(gradientXY)) throw InvalidInputError("synthesize: input gradient has NaN or infinite values");
    if (!maskIn.empty() && (maskIn.type() != CV_8UC1 || maskIn.size() != gradientXY.size()))
        throw InvalidInputError("synthesize: mask must be CV_8U of the gradient's size (" +
                                std::to_string(gradientXY.cols) + "x" + std::to_string(gradientXY.rows) + ")");
    SynthResult R;
    R.engine = o.engine == NnEngine::Exact ? "exact" : "patchmatch";
    cv::Mat mask;
    if (maskIn.empty()) mask = cv::Mat(gradientXY.size(), CV_8U, cv::Scalar(255));
    else cv::compare(maskIn, 0, mask, cv::CMP_NE);
    R.height = cv::Mat::zeros(gradientXY.size(), CV_32F);
    R.matchExemplar = cv::Mat(gradientXY.size(), CV_32S, cv::Scalar(-1));
    R.matchPosition = cv::Mat::zeros(gradientXY.size(), CV_32SC2);
    if (cv::countNonZero(mask) == 0) { R.timeTotal = since(t0); return R; }
    R.route = I.heightRoute ? "height-gradient" : I.mode == ExemplarGradients::Relit ? "relit" : "texture";
    if (I.mode == ExemplarGradients::Relit) {
        const auto tl = Clock::now();
        R.relit = true;
        if (givenLight) {
            R.light.light = *givenLight;
            R.light.method = "given";
        } else {
            LightSearchOptions ls = o.lightSearch;
            ls.threads = o.threads;
            R.light = estimateLightFromGradients(gradientXY, maskIn, I.set, ls);
        }
        I.prepareFor(&R.light.light);
        R.timeLight = since(tl);
    } else {
        I.prepareFor(nullptr);
    }
    R.timeKnn = I.prepSeconds;

    // scale: resample the input to the exemplars' pitch
    std::vector<cv::Mat> g(2);
    cv::split(gradientXY, g);
    cv::Mat work = mask;
    const double s = o.inputMmPerPixel > 0 ? o.inputMmPerPixel / I.exMm : 1.0;
    const bool resampled = std::fabs(s - 1.0) > 0.01;
    if (resampled) {
        const cv::Size sz(std::max(1, int(std::lround(gradientXY.cols * s))), std::max(1, int(std::lround(gradientXY.rows * s))));
        for (auto& p : g) { cv::resize(p, p, sz, 0, 0, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR); p /= s; }
        cv::resize(mask, work, sz, 0, 0, cv::INTER_NEAREST);
    }
    int levels = int(I.libs.size());
    while (levels > 1 && std::min(g[0].cols, g[0].rows) * std::ldexp(1.0, -(levels - 1)) < 8 * o.patchSize) --levels;

    const bool exact = o.engine == NnEngine::Exact;
    const int totalSteps = std::max(1, levels * (o.emIterations + 1));
    int step = 0;
    // the levels' buffers are kept between runs: fresh multi-MB vectors cost page faults
    // (10 % of a 512^2 run on these VMs); every field is reassigned below
    std::vector<Level>& L = I.levelBuffers;
    L.resize(size_t(levels));
    cv::Mat Hprev;  // coarser level's unpadded height
    for (int l = levels - 1; l >= 0; --l) {
        const auto tp = Clock::now();
        const PatchLibrary& lib = I.libs[l];
        Level& lv = L[l];
        cv::Mat gx = downsample(g[0], l) * std::ldexp(1.0, l), gy = downsample(g[1], l) * std::ldexp(1.0, l);
        cv::Mat m8 = work;
        if (l > 0) {
            cv::Mat mf;
            work.convertTo(mf, CV_32F, 1.0 / 255.0);
            mf = downsample(mf, l);
            cv::compare(mf, 0.0, m8, cv::CMP_GT);
        }
        // Height-gradient sets take inputs in mm per pixel already: nothing to normalize
        // (normalizing would rescale the heights by the two fields' furrow densities).
        buildTarget(lv, gx, gy, m8, lib, o.normalizeContrast && I.gradModel != Impl::kHeight);
        const TargetLevel& t = lv.t;
        SearchParams sp;
        sp.searchSteps = o.searchSteps;
        sp.randomCandidates = o.randomCandidates;
        sp.enrichment = o.enrichmentK > 0;
        sp.threads = o.threads;
        const bool coarsest = l == levels - 1;
        if (coarsest) {
            randomInit(lib, t, lv.nnf, mixSeed(o.seed, l, 1), o.threads);
        } else {
            // warm start from the coarser level: matches x2 and the upsampled height
            const Level& c = L[l + 1];
            lv.nnf.assign(t.centres.size(), Match{});
            Rng rng(mixSeed(o.seed, l, 2));
            for (size_t i = 0; i < t.centres.size(); ++i) {
                const int x = t.centres[i] % t.W, y = t.centres[i] / t.W;
                const int cx = std::clamp(x / 2, c.t.r, c.t.W - 1 - c.t.r), cy = std::clamp(y / 2, c.t.r, c.t.H - 1 - c.t.r);
                const int j = c.t.centreAt[size_t(cy) * c.t.W + cx];
                Match m;
                if (j >= 0) {
                    m = c.nnf[j];
                    m.x = int16_t(std::clamp(2 * m.x + (x & 1), 0, lib.ex[m.e].W - 1));
                    m.y = int16_t(std::clamp(2 * m.y + (y & 1), 0, lib.ex[m.e].H - 1));
                }
                if (j < 0 || !lib.ex[m.e].isValid(m.x, m.y)) m = lib.randomCentre(rng);
                lv.nnf[i] = m;
            }
            cv::Mat up;
            cv::resize(Hprev, up, cv::Size(t.W, t.H), 0, 0, cv::INTER_LINEAR);
            setHeight(lib, lv.t, up);
        }
        R.timePrepare += since(tp);

        cv::Mat H;
        double prevEnergy = -1;
        // coarsest: the gradient-only pass + emIterations M-steps; a finer level: emIterations
        // M-steps, or with emIterations = 0 one gradient-only pass (warm started) so that
        // every level has matches and heights
        const int iterations = coarsest ? o.emIterations + 1 : std::max(1, o.emIterations);
        for (int it = 0; it < iterations; ++it) {
            const bool useH = o.emIterations > 0 && !(coarsest && it == 0);  // the paper's initialisation: gradients only
            const auto ts = Clock::now();
            if (exact) {
                exactSearch(lib, t, lv.nnf, lv.dist, useH, o.threads);
            } else {
                computeDistances(lib, t, lv.nnf, lv.dist, useH, o.threads);
                sp.useHeight = useH;
                sp.sweeps = (coarsest && it == 0) ? o.pmIterationsFirst : (it == 0 ? o.pmIterationsLevel : o.pmIterationsEm);
                sp.seed = mixSeed(o.seed, l, it, 3);
                patchMatchSearch(lib, t, lv.nnf, lv.dist, sp);
            }
            R.timeSearch += since(ts);
            const double e = meanOf(lv.dist);
            R.energy.push_back(e);
            R.energyLevel.push_back(l);
            const auto tv = Clock::now();
            H = vote(lib, lv, o.robustVoting, o.threads);
            R.timeVote += since(tv);
            reportProgress(progress, "synth", double(++step) / totalSteps);
            if (useH && prevEnergy > 0 && std::fabs(prevEnergy - e) <= o.stopTolerance * prevEnergy) break;
            if (useH) prevEnergy = e;
        }
        Hprev = H;
    }

    // finest level: outputs
    const Level& f = L[0];
    cv::Mat H = Hprev;
    cv::Mat ex(H.size(), CV_32S, cv::Scalar(-1)), pos(H.size(), CV_32SC2, cv::Scalar(0, 0));
    for (size_t i = 0; i < f.t.centres.size(); ++i) {
        const int x = f.t.centres[i] % f.t.W, y = f.t.centres[i] / f.t.W;
        const Match& m = f.nnf[i];
        ex.at<int>(y, x) = m.e;
        pos.at<cv::Vec2i>(y, x) = cv::Vec2i(m.x, m.y);
    }
    R.windows = (long long)f.t.centres.size();
    R.meanPatchDistance = meanOf(f.dist);
    R.contrastScale = f.contrast;
    // (skipped with an estimated light: measured in synth_bench, a wrong light makes the gain overshoot)
    if (o.restoreSpread && (I.gradModel == Impl::kHeight || (I.gradModel == Impl::kRelit && givenLight))) {
        // Gain: the least-squares factor s making the exemplars' gradient operator applied
        // to s*H_s match the (contrast-normalized) input, over the mask. The operator is
        // known for relit sets (shade + Sobel) and height-gradient sets (Sobel); it
        // corrects the flattening of EM (FINDINGS: spread 0.75-0.95 of the truth).
        double gain = 1.0;
        cv::Mat& Hs = I.scratch[0];  // reused: fresh planes are page faults (sobelGradient's outputs are always fresh)
        for (int it = 0; it < (I.gradModel == Impl::kRelit ? 3 : 1); ++it) {
            cv::Mat sx, sy;
            H.convertTo(Hs, CV_32F, gain);
            if (I.gradModel == Impl::kRelit) sobelGradient(shadeHeight(Hs, I.exMm, I.preparedLight), sx, sy);
            else sobelGradient(Hs, sx, sy);
            double num = 0, den = 0;
            for (int y = 0; y < H.rows; ++y) {
                const uchar* m = f.mask.ptr<uchar>(y);
                const float *a = sx.ptr<float>(y), *b = sy.ptr<float>(y), *u = g[0].ptr<float>(y), *v = g[1].ptr<float>(y);
                for (int x = 0; x < H.cols; ++x)
                    if (m[x]) {
                        num += double(a[x]) * f.contrast * u[x] + double(b[x]) * f.contrast * v[x];
                        den += double(a[x]) * a[x] + double(b[x]) * b[x];
                    }
            }
            if (!(den > 0) || !(num > 0)) break;
            gain = std::clamp(gain * num / den, 1.0, 1.5);  // EM only flattens (0.7-0.95 of the truth)
        }
        R.spreadScale = gain;
        H *= gain;
    }
    if (o.fitGradients && (I.gradModel == Impl::kHeight || I.gradModel == Impl::kRelit)) {
        const auto tf = Clock::now();
        cv::Mat &ngx = I.scratch[1], &ngy = I.scratch[2];
        g[0].convertTo(ngx, CV_32F, f.contrast);
        g[1].convertTo(ngy, CV_32F, f.contrast);
        const GradientFitResult fit = fitHeightToGradient(H, ngx, ngy, f.mask, I.exMm,
                                                          I.gradModel == Impl::kRelit ? &I.preparedLight : nullptr,
                                                          o.gradientFit, I.fitWorkspace);
        H = fit.height;
        R.fitted = true;
        R.fitResidualBefore = fit.dataBefore;
        R.fitResidualAfter = fit.dataAfter;
        R.timeFit = since(tf);
    }
    if (o.fitOperator && I.gradModel == Impl::kTexture) {
        const auto tf = Clock::now();
        cv::Mat ngx, ngy;
        g[0].convertTo(ngx, CV_32F, f.contrast);
        g[1].convertTo(ngy, CV_32F, f.contrast);
        const OperatorFitResult fit = fitHeightToOperator(H, ngx, ngy, f.mask, o.operatorFit);
        H = fit.height;
        R.operatorFitted = true;
        R.explainedBefore = fit.explainedBefore;
        R.explainedAfter = fit.explainedAfter;
        R.timeFit = since(tf);
    }
    if (resampled) {
        cv::resize(H, H, gradientXY.size(), 0, 0, cv::INTER_LINEAR);
        cv::resize(ex, ex, gradientXY.size(), 0, 0, cv::INTER_NEAREST);
        cv::resize(pos, pos, gradientXY.size(), 0, 0, cv::INTER_NEAREST);
    }
    H.copyTo(R.height, mask);
    ex.copyTo(R.matchExemplar, mask);
    pos.copyTo(R.matchPosition, mask);
    R.timeTotal = since(t0);
    return R;
}

cv::Mat heightPreview(const cv::Mat& heightMm, double mmPerPixel) {
    if (heightMm.empty() || heightMm.type() != CV_32FC1) throw InvalidInputError("heightPreview: need a CV_32F height image");
    double lo = 0, hi = 0;
    cv::minMaxLoc(heightMm, &lo, &hi);
    const double range = std::max({std::fabs(lo), std::fabs(hi), 1e-6});
    cv::Mat u8, colour, shaded, grey, out;
    heightMm.convertTo(u8, CV_8U, 127.5 / range, 127.5);
    cv::applyColorMap(u8, colour, cv::COLORMAP_TURBO);
    shadeHeight(heightMm, mmPerPixel, lightFromAngles(-135, 45, 0.3)).convertTo(grey, CV_8U, 255.0);
    cv::cvtColor(grey, shaded, cv::COLOR_GRAY2BGR);
    cv::hconcat(colour, shaded, out);
    return out;
}

SynthResult synthesize(const cv::Mat& gradientXY, const cv::Mat& mask, const ExemplarSet& exemplars,
                       const SynthOptions& options, const ProgressCallback& progress) {
    Synthesizer s(exemplars, options);
    return s.run(gradientXY, mask, progress);
}

}  // namespace wrinkle
