// Synthesis benchmark (issue 6): quality on synthetic wrinkled skin with hidden
// truth, and speed of the PatchMatch engine against the exact engine measured in
// the same run. Usage: synth_bench [--quick] [--threads N] [--set-dir DIR] [--speed-only | --compare-only]
//   --quick    2 quality cases instead of 4, smaller exact comparison
//   --set-dir  where the exemplar sets are written (k-NN cache lives there)
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/synth_skin_cases.hpp"
#include "wrinkle/synth/light.hpp"
#include "wrinkle/synth/synthesize.hpp"

using namespace wrinkle;

namespace {

double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string loadAverage() {
    FILE* f = std::fopen("/proc/loadavg", "r");
    char buf[64] = "?";
    if (f) {
        if (!std::fgets(buf, sizeof buf, f)) buf[0] = 0;
        std::fclose(f);
    }
    std::string s(buf);
    return s.substr(0, s.find(' '));
}

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double peakRssMb() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;
}

struct Case {
    std::string name;
    skin::CaseOptions o;
    cv::Vec3d tone;
    double exposure;
};

std::vector<Case> cases(bool quick) {
    std::vector<Case> c;
    auto add = [&](const std::string& n, double orient, double jitter, unsigned seed, cv::Vec3d tone, double exposure) {
        Case k;
        k.name = n;
        k.o.size = 512;
        k.o.furrows = 24;
        k.o.orientationDeg = orient;
        k.o.jitterDeg = jitter;
        k.o.seed = seed;
        k.tone = tone;
        k.exposure = exposure;
        c.push_back(k);
    };
    add("forehead", 0, 15, 101, {0.55, 0.66, 0.86}, 1.0);
    add("mixed", 0, 90, 102, {0.35, 0.48, 0.70}, 0.8);
    if (!quick) {
        add("oblique", 45, 20, 103, {0.60, 0.70, 0.90}, 1.1);
        add("forehead2", 10, 20, 104, {0.45, 0.55, 0.75}, 0.7);
    }
    return c;
}

struct Row {
    double corr = 0, rmse = 0, spread = 0, seconds = 0;
    int n = 0;
    void add(const skin::Score& s, double t) { corr += s.correlation; rmse += s.rmse; spread += s.spreadRatio; seconds += t; ++n; }
    void print(const char* label) const {
        std::printf("  %-46s corr %.3f  RMSE %.3f mm  spread %.2f  (%.2f s/case)\n", label, corr / n, rmse / n, spread / n, seconds / n);
    }
};

}  // namespace

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress is visible when redirected
    bool quick = false, compareOnly = false, speedOnly = false;
    int threads = 2;
    std::string setDir = (std::filesystem::temp_directory_path() / "wrinkle_synth_bench").string();
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--quick")) quick = true;
        else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--set-dir") && i + 1 < argc) setDir = argv[++i];
        else if (!std::strcmp(argv[i], "--compare-only")) compareOnly = true;
        else if (!std::strcmp(argv[i], "--speed-only")) speedOnly = true;
    }
    const double mm = 0.25;
    skin::Light texLight;  // exemplar texture light: from the top-left, 45 deg up
    texLight.azimuthDeg = -120;
    SynthOptions opt;  // library defaults, with an explicit exemplar-gradient mode per row
    opt.threads = threads;
    SynthOptions texOpt = opt;
    texOpt.exemplarGradients = ExemplarGradients::Texture;

    std::printf("synth_bench: 512x512 targets at %.2f mm/px, 6 exemplars of 256x256 (rotations 0..150), %d threads\n", mm, threads);
    ExemplarSet texSet = skin::makeExemplarSet(256, mm, 7, texLight, 6);
    texSet.save(setDir + "/texture");
    texSet = ExemplarSet::load(setDir + "/texture");

    // --- quality -------------------------------------------------------------
    if (!compareOnly && !speedOnly) {
    Row same, sameRelitEst, diffTex, diffRelitEst, diffRelitTrue, grad, samePreset, diffPreset;
    // wrinkle-synth synth's defaults for a photo against this set of rotated copies (issue 18:
    // the copies re-formed through the unrotated crop's operator, then the texture route with one
    // level, the gradient-only pass and the operator fit; measured on tests/bench/synth_indep_bench,
    // which also runs these cases through the CLI)
    const SynthOptions preset = [&] {
        SynthOptions p = recommendedSynthOptions(GradientKind::Luminance, texSet, false);
        p.threads = threads;
        return p;
    }();
    double azErr = 0;
    ExemplarSet heightSet = texSet;  // G_e = gradient of H_e, for height-gradient inputs
    for (auto& e : heightSet.exemplars) sobelGradient(e.h, e.gx, e.gy);
    heightSet.folder.clear();
    heightSet.gradientKind = GradientKind::HeightSobel;
    Synthesizer texSynth(texSet, texOpt), heightSynth(heightSet, texOpt);
    std::printf("prepare (pyramid + k-NN tables, first run computes and caches): texture set %.2f s\n", texSynth.preparationSeconds());
    for (const Case& c : cases(quick)) {
        const cv::Mat truth = skin::makeHeight(c.o);
        const cv::Mat photo = skin::shade(truth, mm, texLight, c.tone, c.exposure);
        SynthResult r = texSynth.run(gradientFromImage(photo), {});
        same.add(skin::score(r.height, truth), r.timeTotal);
        r = synthesize(gradientFromImage(photo), {}, texSet, preset);
        samePreset.add(skin::score(r.height, truth), r.timeTotal);
        r = synthesize(gradientFromImage(photo), {}, texSet, opt);  // default: relit, light estimated
        sameRelitEst.add(skin::score(r.height, truth), r.timeTotal);
        r = heightSynth.run(gradientFromHeight(truth), {});
        grad.add(skin::score(r.height, truth), r.timeTotal);
        // 60 degrees between the texture light and the photo light
        skin::Light photoLight = texLight;
        photoLight.azimuthDeg += 60;
        const cv::Mat g60 = gradientFromImage(skin::shade(truth, mm, photoLight, c.tone, c.exposure));
        r = texSynth.run(g60, {});
        diffTex.add(skin::score(r.height, truth), r.timeTotal);
        r = synthesize(g60, {}, texSet, preset);
        diffPreset.add(skin::score(r.height, truth), r.timeTotal);
        r = synthesize(g60, {}, texSet, opt);  // default: relit, light estimated from the gradients
        diffRelitEst.add(skin::score(r.height, truth), r.timeTotal);
        const LightEstimate est = r.light;
        const double tEst = r.timeLight;
        double az = std::atan2(est.light.direction.y(), est.light.direction.x()) * 180 / CV_PI - photoLight.azimuthDeg;
        az = std::fabs(std::remainder(az, 360.0));
        azErr += az;
        Light trueLight = lightFromAngles(photoLight.azimuthDeg, photoLight.elevationDeg, photoLight.ambient);
        SynthOptions given = opt;
        given.hasLight = true;
        given.light = trueLight;
        r = synthesize(g60, {}, texSet, given);
        diffRelitTrue.add(skin::score(r.height, truth), r.timeTotal);
        std::printf("  case %-10s done (60 deg: %s, azimuth error %.0f deg, %.2f s)\n", c.name.c_str(),
                    est.report().c_str(), az, tEst);
    }
    std::printf("quality (mean over %d cases, height vs hidden truth):\n", same.n);
    same.print("same light, texture exemplars (paper)");
    sameRelitEst.print("same light, relit, estimated light (>= 0.82)");
    diffTex.print("60 deg apart, texture exemplars (paper)");
    diffRelitEst.print("60 deg, relit exemplars, estimated light (>= 0.75)");
    diffRelitTrue.print("60 deg, relit exemplars, true light");
    grad.print("height-gradient input (>= 0.95)");
    samePreset.print("same light, CLI photo defaults (operator relight)");
    diffPreset.print("60 deg apart, CLI photo defaults (operator relight)");
    std::printf("  mean light azimuth error %.1f deg\n", azErr / same.n);
    }  // quality

    // --- speed ---------------------------------------------------------------
    if (!compareOnly) {
        skin::CaseOptions o;
        o.size = 512;
        o.furrows = 24;
        o.seed = 201;
        const cv::Mat truth = skin::makeHeight(o);
        const cv::Mat g = gradientFromImage(skin::shade(truth, mm, texLight));
        // the speed figures use a given light (relit set prepared once, as in a capture session)
        SynthOptions so = opt;
        so.hasLight = true;
        so.light = lightFromAngles(texLight.azimuthDeg, texLight.elevationDeg, texLight.ambient);
        Synthesizer relitSynth(texSet, so);
        relitSynth.run(g, {});  // warm-up
        double best = 1e9, cpu = 1e9;
        std::vector<double> walls;
        SynthResult r;
        for (int i = 0; i < 5; ++i) {
            const double c0 = cpuSeconds();
            r = relitSynth.run(g, {});
            cpu = std::min(cpu, cpuSeconds() - c0);
            best = std::min(best, r.timeTotal);
            walls.push_back(r.timeTotal);
        }
        std::printf("speed 512x512 vs 6x256x256: wall median %.3f s, best %.3f s, CPU %.3f s (5 runs; target <= 0.5 s wall; "
                    "load average %s)\n  %s\n",
                    median(walls), best, cpu, loadAverage().c_str(), r.report().c_str());
        // 640x480 face-sized image, 30 %% of the pixels in the mask
        cv::Mat face(480, 640, CV_32FC2, cv::Scalar(0, 0)), mask(480, 640, CV_8U, cv::Scalar(0));
        const cv::Mat big = skin::shade(skin::makeHeight([] { skin::CaseOptions q; q.size = 640; q.furrows = 30; q.seed = 9; return q; }()), mm, texLight);
        gradientFromImage(big)(cv::Rect(0, 0, 640, 480)).copyTo(face);
        cv::rectangle(mask, cv::Rect(120, 30, 400, 130), 255, cv::FILLED);   // forehead
        cv::rectangle(mask, cv::Rect(40, 200, 130, 120), 255, cv::FILLED);   // crow's feet
        cv::rectangle(mask, cv::Rect(470, 200, 130, 120), 255, cv::FILLED);
        cv::rectangle(mask, cv::Rect(250, 330, 140, 60), 255, cv::FILLED);   // nasolabial
        const double frac = cv::countNonZero(mask) / double(mask.total());
        best = 1e9;
        cpu = 1e9;
        walls.clear();
        for (int i = 0; i < 5; ++i) {
            const double c0 = cpuSeconds();
            const double w = relitSynth.run(face, mask).timeTotal;
            best = std::min(best, w);
            walls.push_back(w);
            cpu = std::min(cpu, cpuSeconds() - c0);
        }
        std::printf("speed 640x480 with %.0f %% masked: wall median %.3f s, best %.3f s, CPU %.3f s (5 runs; target <= 0.3 s "
                    "wall)\n",
                    100 * frac, median(walls), best, cpu);
        // a new light on a prepared relit synthesizer (wrinkle-synth: one light per face
        // region) against preparing a relit synthesizer afresh for it, same options
        SynthOptions lo = opt;
        lo.enrichmentK = 0;  // as wrinkle-synth's relit regions
        lo.cacheKnn = false;
        Synthesizer shared(texSet, lo);
        const cv::Mat tiny = g(cv::Rect(0, 0, 16, 16)).clone();
        std::vector<double> change, fresh;
        for (int i = 0; i < 9; ++i) {
            const Light l = lightFromAngles(-120 + 15 * i, 50, 0.3);
            const double tl = shared.run(tiny, {}, l).timeLight;
            if (i > 0) change.push_back(tl);  // the first light also builds the normal-gradient planes
            SynthOptions fo = lo;
            fo.hasLight = true;
            fo.light = l;
            const auto t0 = std::chrono::steady_clock::now();
            Synthesizer once(texSet, fo);
            fresh.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::printf("relit light change (6 x 256^2, no k-NN): %.1f ms median vs %.1f ms for a fresh relit synthesizer "
                    "(x%.1f faster)\n",
                    1e3 * median(change), 1e3 * median(fresh), median(fresh) / median(change));
    }
    if (!speedOnly) {
        // Exact vs fast on downsized cases, same options otherwise. The two engines'
        // EM trajectories diverge after the first E-step (different matches vote
        // different heights, and exact EM is not a global minimizer), so the final
        // energy of one case scatters both ways (measured 0.77..1.29): the figures
        // are means over several cases, at the library's 1 EM iteration and at 2.
        const int n = quick ? 64 : 96, es = 64;
        const std::vector<unsigned> seeds = quick ? std::vector<unsigned>{301, 302, 303}
                                                  : std::vector<unsigned>{301, 302, 303, 304, 305, 306};
        ExemplarSet small = skin::makeExemplarSet(es, mm, 7, texLight, 6);
        SynthOptions so = texOpt;
        so.pyramidLevels = 1;
        Synthesizer fast(small, [&] { SynthOptions f = so; f.engine = NnEngine::PatchMatch; return f; }());
        double tExact = 0, tFast = 0, cExact = 0, cFast = 0, dist = 0, corrEx = 0, corrPm = 0, distMax = 0;
        double energy[2] = {0, 0}, energyMin[2] = {1e9, 1e9}, energyMax[2] = {0, 0};
        for (unsigned seed : seeds) {
            skin::CaseOptions o;
            o.size = n;
            o.furrows = 6;
            o.seed = seed;
            const cv::Mat truth = skin::makeHeight(o);
            const cv::Mat g = gradientFromImage(skin::shade(truth, mm, texLight));
            SynthOptions eo = so;
            eo.engine = NnEngine::Exact;
            // the gradient-only pass: the same search problem for both engines
            eo.emIterations = 0;
            const SynthResult ex0 = synthesize(g, {}, small, eo);
            SynthOptions po = eo;
            po.engine = NnEngine::PatchMatch;
            const SynthResult pm0 = synthesize(g, {}, small, po);
            const double d = pm0.meanPatchDistance / ex0.meanPatchDistance;
            dist += d / seeds.size();
            distMax = std::max(distMax, d);
            for (int em = 1; em <= 2; ++em) {
                eo.emIterations = em;
                double c0 = cpuSeconds();
                const SynthResult ex = synthesize(g, {}, small, eo);
                const double ce = cpuSeconds() - c0;
                SynthResult pm;
                c0 = cpuSeconds();
                if (em == so.emIterations) pm = fast.run(g, {});  // the library default, prepared once
                else { po.emIterations = em; pm = synthesize(g, {}, small, po); }
                const double cf = cpuSeconds() - c0;
                const double r = pm.energy.back() / ex.energy.back();
                energy[em - 1] += r / seeds.size();
                energyMin[em - 1] = std::min(energyMin[em - 1], r);
                energyMax[em - 1] = std::max(energyMax[em - 1], r);
                if (em == so.emIterations) {
                    tExact += ex.timeTotal; tFast += pm.timeTotal; cExact += ce; cFast += cf;
                    corrEx += skin::score(ex.height, truth).correlation / seeds.size();
                    corrPm += skin::score(pm.height, truth).correlation / seeds.size();
                }
            }
        }
        std::printf("exact vs patchmatch, %zu cases %dx%d vs 6x%dx%d, 1 level: exact %.2f s, patchmatch %.3f s per case "
                    "(+ k-NN tables %.3f s once): speed-up x%.0f (CPU x%.0f); corr exact %.3f fast %.3f\n",
                    seeds.size(), n, n, es, es, tExact / seeds.size(), tFast / seeds.size(), fast.preparationSeconds(),
                    tExact / tFast, cExact / cFast, corrEx, corrPm);
        std::printf("accuracy of the fast engine: gradient-pass distance ratio mean %.3f (max %.3f; target <= 1.10); "
                    "final energy ratio mean %.3f at 1 EM iteration (range %.2f..%.2f), %.3f at 2 (range %.2f..%.2f; "
                    "target within 5 %%)\n",
                    dist, distMax, energy[0], energyMin[0], energyMax[0], energy[1], energyMin[1], energyMax[1]);
    }
    std::printf("peak memory (getrusage maxrss): %.0f MB\n", peakRssMb());
    return 0;
}
