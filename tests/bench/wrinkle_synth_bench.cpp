// Benchmark of the whole wrinkle-synth stage (detect -> synthesize -> displace) on a
// 640x480 face-lab photo and a 10k-vertex built-in face mesh: per-stage times, the
// round-trip score, and ratios against baselines measured in the same run
// (exemplar light = no relighting; no refinement). Target: < 1 s total on 2 cores.
// Usage: wrinkle_synth_bench [REPEATS] [--default-only]; WS_KEEP_SPECULAR=1: removeSpecular off in every variant;
// WS_PHOTO_SMOOTH=MM, WS_PHOTO_ALONG=MM, WS_SFIT_ALONG=W, WS_SPEC_LOCAL=PX, WS_SFIT_HIGHLIGHT=S, WS_DEPTH_SKIN=PX, WS_SHADING_EDGES=0|1, WS_DETECT_ALONG=MM, WS_MIN_COHERENCE=C: photoSmoothMm /
// photoAlongMm / shadingFitOptions.alongWeight / specular.localSkinPx / shadingFitOptions.highlightSoftness / depthSkinColourPx / dropShadingEdges / detectAlongMm / minLineCoherence of every variant
#include <algorithm>
#include <vector>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include <opencv2/imgproc.hpp>

#include "displace_fixtures.hpp"
#include "wrinkle/facelab/evaluation.hpp"

using namespace wrinkle;

namespace {

void line(const char* name, const WrinkleSynthResult& r, const test::RoundTripScore& s) {
    std::printf("%-28s total %.3f s | landmarks %.3f detect %.3f light %.3f synth %.3f displace %.3f "
                "(refine %.3f map %.3f smooth %.3f) | %d regions (%d jobs, %d relit sets), %d -> %d vertices | corr %.3f, dist mean %.3f p95 %.3f mm, "
                "max outside %.4f mm\n",
                name, r.seconds, r.secondsLandmarks, r.secondsDetect, r.secondsLight, r.secondsSynth, r.secondsDisplace,
                r.displace.secondsRefine, r.displace.secondsMap, r.displace.secondsSmooth, int(r.detect.regions.size()),
                int(r.regions.size()), r.relitSets,
                r.displace.inputVertices, r.displace.mesh.numVertices(), s.correlation, s.meanDistanceMm, s.p95DistanceMm,
                r.displace.maxOutsideMm);
}

/// Where the round trip's correlation is lost (issue 7): the synthesized height image
/// against the true height seen at each photo pixel (image space, before the mesh),
/// the mesh-level figure, a ceiling (the true image height put through the same
/// displacement and scoring), and single changes of the default run: the true light,
/// the true wrinkle mask, the pitch, and each of the face-specific steps switched off.
void lossChain(const test::FaceLabCase& c) {
    std::printf("\n== loss chain (correlation of synthesized vs true height) ==\n");
    const Camera& cam = c.input.mapping.camera;
    RenderOptions ro;
    ro.specular = 0;
    const RenderResult clean = render(c.input.mesh, cam, ro);
    const cv::Mat trueImage = heightInImage(c.input.mesh, clean, c.trueHeightMm);
    cv::Mat fieldMask, trueLines;
    c.field.mask.convertTo(fieldMask, CV_32F);
    trueLines = heightInImage(c.input.mesh, clean, fieldMask) > 127;
    const WrinkleSynthOptions base = test::faceLabOptions();
    const WrinkleSynthResult r = runWrinkleSynth(c.input, base);
    const cv::Mat hood = r.detect.wrinkleMask;
    cv::Mat boxes = cv::Mat::zeros(hood.size(), CV_8U);
    for (const auto& g : r.detect.regions) boxes(g.box & cv::Rect(0, 0, hood.cols, hood.rows)).setTo(255);
    boxes &= clean.mask;
    const test::RoundTripScore s = test::scoreRoundTrip(c, r);
    std::printf("mesh level (the issue's figure; vertices in the region boxes): corr %.3f\n", s.correlation);
    std::printf("image, detected neighbourhood: %s\n", compareHeights(r.heightMm, trueImage, hood).report().c_str());
    std::printf("image, region boxes (mesh figure's support): %s\n", compareHeights(r.heightMm, trueImage, boxes).report().c_str());
    {  // ceiling: perfect synthesis in image space, same displacement and scoring
        cv::Mat h = cv::Mat::zeros(trueImage.size(), CV_32F);
        trueImage.copyTo(h, hood);
        WrinkleSynthResult q = r;
        DisplaceOptions d = base.displace;
        d.mmPerUnit = r.displace.mmPerUnit;
        q.displace = displaceWrinkles(c.input.mesh, h, r.lineMask, c.input.mapping, d);
        std::printf("ceiling: true image height in the detected neighbourhood -> mesh: corr %.3f\n",
                    test::scoreRoundTrip(c, q).correlation);
    }
    for (const auto& g : r.regions) {
        cv::Mat m = cv::Mat::zeros(hood.size(), CV_8U);
        hood(g.box).copyTo(m(g.box));
        const HeightComparison hc = compareHeights(r.heightMm, trueImage, m);
        std::printf("  tile %3d,%3d %3dx%3d: foreshortening %.2f, light (region frame) %+.2f %+.2f %+.2f, %5d px, corr %.3f\n",
                    g.box.x, g.box.y, g.box.width, g.box.height, g.foreshortening, g.light.direction.x(),
                    g.light.direction.y(), g.light.direction.z(), hc.pixels, hc.correlation);
    }
    // pitch: the pipeline's fronto-parallel depth / f vs the skin's pitch along its steepest tilt
    std::vector<double> tilted;
    for (int y = 0; y < hood.rows; ++y)
        for (int x = 0; x < hood.cols; ++x) {
            if (!hood.at<uchar>(y, x) || !(clean.depth.at<float>(y, x) > 0)) continue;
            const cv::Vec3f n = clean.normals.at<cv::Vec3f>(y, x);
            const Eigen::Vector3d ray = cam.intrinsics.unproject(x, y, 1.0).normalized();
            const double cosine = std::abs(ray.dot(Eigen::Vector3d(n[0], n[1], n[2])));
            tilted.push_back(1000.0 * clean.depth.at<float>(y, x) / cam.intrinsics.fx / std::max(0.1, cosine));
        }
    std::sort(tilted.begin(), tilted.end());
    if (!tilted.empty())
        std::printf("pitch: pipeline %.3f mm/px (depth / f); skin along its steepest tilt median %.3f, p90 %.3f mm/px\n",
                    r.mmPerPixel, tilted[tilted.size() / 2], tilted[tilted.size() * 9 / 10]);
    // light: estimate vs the face-lab render's light (renderer defaults: one key light, ambient 0.3 of 1.0)
    const RenderOptions renderDefaults;
    Light truth;
    truth.direction = renderDefaults.lights.front().towardLight.normalized();
    truth.ambient = renderDefaults.ambient / (renderDefaults.ambient + renderDefaults.lights.front().intensity);
    std::printf("light: estimated %s; true direction %.3f %.3f %.3f, ambient %.2f; angle %.1f deg\n",
                r.light.report().c_str(), truth.direction.x(), truth.direction.y(), truth.direction.z(), truth.ambient,
                std::acos(std::clamp(r.light.light.direction.dot(truth.direction), -1.0, 1.0)) * 180.0 / M_PI);
    // single changes
    struct Change { const char* name; WrinkleSynthOptions o; cv::Mat mask; };
    std::vector<Change> changes;
    WrinkleSynthOptions o = base;
    o.knownLight = true;
    o.cameraLight = truth;
    changes.push_back({"true light", o, {}});
    changes.push_back({"true wrinkle mask (field furrows)", base, trueLines});
    for (double f : {0.8, 1.25}) {
        o = base;
        o.synth.inputMmPerPixel = f * r.mmPerPixel;
        changes.push_back({f < 1 ? "pitch x0.8" : "pitch x1.25", o, {}});
    }
    o = base;
    o.tilePx = 0;
    changes.push_back({"no tiles (one frame per region)", o, {}});
    o.flattenRegions = false;
    changes.push_back({"no tiles, no tangent plane", o, {}});
    o.outlineMarginPx = 0;
    changes.push_back({"none of the three (before issue 7's fixes)", o, {}});
    for (const auto& ch : changes) {
        WrinkleSynthInput in = c.input;
        in.wrinkleMask = ch.mask;
        const WrinkleSynthResult q = runWrinkleSynth(in, ch.o);
        std::printf("%-44s mesh corr %.3f | image corr %.3f over its neighbourhood, %.3f over the true one | %.3f s\n",
                    ch.name, test::scoreRoundTrip(c, q).correlation,
                    compareHeights(q.heightMm, trueImage, q.detect.wrinkleMask).correlation,
                    compareHeights(q.heightMm, trueImage, [&] {
                        cv::Mat t;
                        cv::dilate(trueLines, t, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(11, 11)));
                        return t;
                    }()).correlation,
                    q.seconds);
    }
}

}  // namespace

int main(int argc, char** argv) {
    int repeats = 3;
    bool defaultOnly = false;  // --default-only: the default variant alone, no loss chain (profiling, quick timing)
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--default-only")) defaultOnly = true;
        else repeats = std::max(1, std::atoi(argv[i]));
    }
    test::FaceLabCaseOptions co;
    co.width = 640;
    co.height = 480;
    co.focalPx = 1000;
    co.distanceM = 0.55;
    co.columns = 111;
    co.rows = 91;
    const auto t0 = std::chrono::steady_clock::now();
    const test::FaceLabCase c = test::makeFaceLabCase(co);
    std::printf("case: %dx%d photo, %d vertices, %d triangles, %d exemplars (%.2f s to make)\n", c.input.image.cols,
                c.input.image.rows, c.input.mesh.numVertices(), c.input.mesh.numTriangles(), c.input.exemplars.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    struct Variant { const char* name; WrinkleSynthOptions o; };
    std::vector<Variant> vs;
    vs.push_back({"default (per-region light)", test::faceLabOptions()});
    WrinkleSynthOptions ex = test::faceLabOptions();
    ex.light = LightMode::Exemplar;
    vs.push_back({"baseline: exemplar light", ex});
    WrinkleSynthOptions gl = test::faceLabOptions();
    gl.light = LightMode::Global;
    vs.push_back({"global light", gl});
    WrinkleSynthOptions before = test::faceLabOptions();  // issue 7's three steps off
    before.tilePx = 0;
    before.flattenRegions = false;
    before.outlineMarginPx = 0;
    vs.push_back({"baseline: whole regions", before});
    WrinkleSynthOptions nr = test::faceLabOptions();
    nr.displace.refine = false;
    vs.push_back({"baseline: no refinement", nr});
    WrinkleSynthOptions ns = test::faceLabOptions();
    ns.displace.smoothing.iterations = 0;
    vs.push_back({"no smoothing", ns});
    for (const double mm : {0.5, 1.0}) {  // photo band-limited before its gradients (Biden needs ~1 mm)
        WrinkleSynthOptions ps = test::faceLabOptions();
        ps.photoSmoothMm = mm;
        vs.push_back({mm == 0.5 ? "photo smoothing 0.5 mm" : "photo smoothing 1.0 mm", ps});
    }
    if (defaultOnly) vs.resize(1);
    if (std::getenv("WS_KEEP_SPECULAR"))  // every variant without the highlight removal (synth/specular.hpp)
        for (auto& v : vs) v.o.removeSpecular = false;
    // every variant with this photo smoothing (isotropic, along the lines; mm) / shading-fit line weight
    // (ShadingFitOptions::alongWeight):
    // the defaults before and after a change, same run
    if (const char* e = std::getenv("WS_PHOTO_SMOOTH"))
        for (auto& v : vs) v.o.photoSmoothMm = std::atof(e);
    if (const char* e = std::getenv("WS_PHOTO_ALONG"))
        for (auto& v : vs) v.o.photoAlongMm = std::atof(e);
    if (const char* e = std::getenv("WS_SFIT_ALONG"))
        for (auto& v : vs) v.o.shadingFitOptions.alongWeight = std::atof(e);
    if (const char* e = std::getenv("WS_SHADING_EDGES"))  // dropShadingEdges of every variant (0 = off)
        for (auto& v : vs) v.o.dropShadingEdges = std::atoi(e) != 0;
    if (const char* e = std::getenv("WS_DETECT_ALONG"))  // detectAlongMm of every variant (0 = off)
        for (auto& v : vs) v.o.detectAlongMm = std::atof(e);
    if (const char* e = std::getenv("WS_MIN_COHERENCE"))  // minLineCoherence of every variant (0 = off)
        for (auto& v : vs) v.o.minLineCoherence = std::atof(e);
    if (const char* e = std::getenv("WS_DEPTH_SKIN"))  // depthSkinColourPx of every variant
        for (auto& v : vs) v.o.depthSkinColourPx = std::atof(e);
    if (const char* e = std::getenv("WS_SPEC_LOCAL"))  // SpecularOptions::localSkinPx of every variant (0 = global skin colour)
        for (auto& v : vs) v.o.specular.localSkinPx = std::atof(e);
    if (const char* e = std::getenv("WS_SFIT_HIGHLIGHT"))  // ShadingFitOptions::highlightSoftness of every variant (0 = off)
        for (auto& v : vs) v.o.shadingFitOptions.highlightSoftness = std::atof(e);
    double best0 = 1e9;
    for (const auto& v : vs) {
        double best = 1e9, bestCpu = 1e9;
        std::vector<double> walls;
        WrinkleSynthResult keep;
        for (int i = 0; i < repeats; ++i) {
            const std::clock_t c0 = std::clock();
            WrinkleSynthResult r = runWrinkleSynth(c.input, v.o);
            bestCpu = std::min(bestCpu, double(std::clock() - c0) / CLOCKS_PER_SEC);
            walls.push_back(r.seconds);
            if (r.seconds < best) { best = r.seconds; keep = std::move(r); }
        }
        std::sort(walls.begin(), walls.end());
        if (!walls.empty()) std::printf("%-28s wall median of %d runs %.3f s\n", v.name, repeats, walls[walls.size() / 2]);
        line(v.name, keep, test::scoreRoundTrip(c, keep));
        std::printf("%-28s process CPU time (all threads) %.3f s; wall %.3f s (wall is inflated when other jobs share the cores)\n", "",
                    bestCpu, best);
        if (&v == &vs.front()) best0 = best;
        else std::printf("%-28s time ratio default / this: %.2f\n", "", best0 / best);
    }
    std::printf("target: total < 1 s on 2 cores (paper: about 10 s); best default %.3f s -> %s\n", best0,
                best0 < 1.0 ? "met" : "NOT met");
    if (!defaultOnly) lossChain(c);
    return 0;
}
