// Gradient-domain texture optimization, paper 3.3 Eq. 1 (EM after Kwatra et al.
// 2005 with the paper's changes), coarse to fine over a pyramid: the options, the
// route, and the EM loop. The roles it calls are in detail_synthesizer.hpp's files.
#include "wrinkle/synth/synthesize.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "synth/detail_synthesizer.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

using namespace synth_detail;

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
    if (operatorRelit) s << "; rotated copies re-formed through the unrotated exemplar's operator";
    if (relit) s << "; relit, " << light.report() << " (" << timeLight << " s)";
    if (operatorFitted) s << "; operator fit, explained " << explainedBefore << " -> " << explainedAfter << " (" << timeFit << " s)";
    if (fitted) s << "; gradient fit " << fitResidualBefore << " -> " << fitResidualAfter << " (" << timeFit << " s)";
    return s.str();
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
        I.mode = autoExemplarGradients(set, options.hasLight, options.operatorRelight);
    } else {
        I.mode = options.exemplarGradients;
        if (I.mode == ExemplarGradients::Texture && options.inputKind == GradientKind::Luminance &&
            isHeightKind(set.gradientKind))
            throw InvalidInputError("synthesize: the input is a photo (luminance gradient) but the exemplar set has height "
                                    "gradients (" + std::string(toString(set.gradientKind)) +
                                    "): its own gradients cannot match a photo; use relit exemplar gradients");
    }
    if (I.mode == ExemplarGradients::Texture && !I.heightRoute && options.operatorRelight && !set.texturesShareOneLight()) {
        // the rotated copies' textures re-formed under the unrotated crop's light through a linear
        // operator fitted to the crop's own height and texture (no shading model, no light)
        std::vector<int> ref;
        for (int i = 0; i < set.size(); ++i)
            if (std::fabs(std::remainder(set.exemplars[i].rotationDeg, 360.0)) < 0.5) ref.push_back(i);
        if (ref.empty()) ref.push_back(0);
        cv::Mat hs, gxs, gys, ms;
        {
            std::vector<cv::Mat> hv, gxv, gyv, mv;
            for (int i : ref) {
                const Exemplar& e = set.exemplars[i];
                hv.push_back(e.h); gxv.push_back(e.gx); gyv.push_back(e.gy); mv.push_back(e.validMask());
            }
            cv::vconcat(hv, hs); cv::vconcat(gxv, gxs); cv::vconcat(gyv, gys); cv::vconcat(mv, ms);
        }
        const LinearGradientOperator K = fitGradientOperator(hs, gxs, gys, ms, options.operatorFit);
        I.operatorRelit = true;
        for (int i = 0; i < set.size(); ++i)
            if (std::find(ref.begin(), ref.end(), i) == ref.end()) {
                cv::Mat gx, gy;  // fresh planes: the caller's set shares its planes with I.set
                K.apply(set.exemplars[i].h, gx, gy);
                I.set.exemplars[i].gx = gx;
                I.set.exemplars[i].gy = gy;
            }
    }
    if (I.mode == ExemplarGradients::Texture) I.prepareFor(nullptr);
    else if (options.hasLight) I.prepareFor(&options.light);
    guard.release();
}

Synthesizer::~Synthesizer() { delete impl_; }
const SynthOptions& Synthesizer::options() const { return impl_->opt; }
double Synthesizer::preparationSeconds() const { return impl_->prepSeconds; }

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
    // (a slope in mm per mm times the input's pitch)
    const cv::Mat gradientXY =
        heightRoute && !gradientIn.empty()
            ? sobelEquivalent(gradientIn, opt.inputKind, opt.inputMmPerPixel > 0 ? opt.inputMmPerPixel : exMm)
            : gradientIn;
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
    R.operatorRelit = I.operatorRelit;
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
        R.spreadScale = I.spreadGain(H, f, g);
        H *= R.spreadScale;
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
