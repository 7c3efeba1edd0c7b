// Benchmark of "depth that follows the photo" (pipeline/height_from_shading.hpp): face-lab
// renders of the ICT mean face (data/ict_face.wfm) with furrows 0.3-1.0 mm deep, the whole
// wrinkle-synth stage with the Lee Perry-Smith exemplars (data/exemplars_lps), synthesized
// vs true height inside the detected neighbourhood (image space): RMS ratio and correlation,
// with the height scale from shading and the shading fit (default), without either (the
// exemplars' depth) and with the scale only (no shading fit), same run. A face-lab
// self-check: the render's shading is the Lambertian model that the fit inverts. Issue 21
// target: RMS within 0.8-1.25x of the truth, correlation >= 0.7.
// --photo-look: each case is also re-shaded by facelab/photo_look.hpp (a model the scale step
// and the shading fit do not assume: blotchy albedo, beard and brows, Blinn-Phong key light
// with oily forehead and nose highlights, a coloured fill light, a soft shadow band, exposure,
// gamma 2.2, sensor noise) from the furrowed surface's shading normals
// (render/shading_normals.hpp), and the same columns are reported for it beside the
// Lambertian rows: the independent depth check.
// DS_SPEC=0|1, DS_SPEC_GAMMA, DS_SPEC_SMOOTH, DS_SPEC_LOCAL (removeSpecular and its options), DS_DEPTH_SKIN (depthSkinColourPx), DS_SHADING_EDGES=0|1 (dropShadingEdges), DS_SHADING_SHARE (DetectOptions::maxShadingShare), DS_DETECT_ALONG (detectAlongMm), DS_MIN_COHERENCE (minLineCoherence), DS_MIN_CONTRAST, DS_FAINT_ELONG (DetectOptions::minLineContrast, faintElongation),
// DS_LOOK_SPEC, DS_LOOK_GAMMA, DS_LOOK_BLOTCHES, DS_LOOK_SHADOW, DS_LOOK_NOISE, DS_LOOK_FILL (a factor), DS_LOOK_WHITE_KEY, DS_LOOK_EXPOSURE:
// PhotoLookOptions of the independent rows (specular and specularOily, gamma, ...).
// Usage: depth_scale_bench [CASES] [--photo-look]
// Environment (what limits the correlation; each changes the default WrinkleSynthOptions):
// DS_LIGHT=exemplar|global|per-region, DS_TEXTURE=1 (the texture route with the synth module's
// recommended options), DS_OPFIT, DS_KNOWN_LIGHT (the render's light), DS_LEVELS, DS_EM,
// DS_PATCH, DS_LAMBDA, DS_FLAT, DS_TILE, DS_SMOOTH (photoSmoothMm), DS_ALONG (photoAlongMm), DS_MAXSCALE, DS_MAXDEPTH (maxDepthMm), DS_PITCH (the
// synthesizer's input pitch, mm/px), DS_GFIT/DS_PRIOR/DS_CG/DS_GN (the gradient fit),
// DS_SS_MESH=0|1, DS_SFIT_MESH=0|1 (meshShading of the scale step and the fit), DS_SS_MINCORR, DS_SS_SHARE (its minCorrelation, shareScale), DS_SFIT=0|1 (shadingFit of the first column: the coarse height fitted to the photo's
// shading), DS_SFIT_HP, DS_SFIT_LP, DS_SFIT_DETAIL, DS_SFIT_W, DS_SFIT_PRIOR, DS_SFIT_SMOOTH,
// DS_SFIT_GN, DS_SFIT_RIDGE, DS_SFIT_ALONG, DS_SFIT_ALONG_SIGMA, DS_SFIT_DETAIL_GAIN, DS_SFIT_MEASURED, DS_SFIT_SHADE_DETAIL, DS_SFIT_CLAMP, DS_SFIT_HIGHLIGHT (its options), DS_DEBUG_BANDS (the true height's predicted contrast per band),
// DS_KNOWN_AMBIENT (with DS_KNOWN_LIGHT: the photo-look rows' ambient share), DS_LINEARIZE (the photo-look image's gamma
// undone before the run: a diagnostic), DS_ONLY_LOOK (with --photo-look: skip the Lambertian rows), DS_ORACLE (also the correlation with each region's scale set to the truth's RMS there, and with the regions without a true furrow set to 0), DS_SHARES (each kept line's mesh-shading share and coherence with the truth's label; DS_SFIT=0 makes it faster), DS_DEBUG also writes ds_boxes*.png (regions green with a true furrow, red without), DS_ONLY_SCALE (skip the exemplar-depth run), DS_YAW (deg: every case at this yaw instead of -8 / +12 alternating), DS_DEBUG (blurred / clipped / shifted
// correlations and ds_case*.png, ds_region*.png pictures).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/detect/shading_edges.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/facelab/photo_look.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/render/renderer.hpp"
#include "wrinkle/render/shading_normals.hpp"
#include "wrinkle/io/image_io.hpp"
#include <opencv2/imgproc.hpp>
#include "wrinkle/synth/line_directions.hpp"
#include "wrinkle/synth/synthesize.hpp"

using namespace wrinkle;

namespace {

/// `height` with each detected region's part (the depth-scale stage's masks: the region's box
/// grown by `grow`, the neighbourhood not taken by an earlier region) scaled so that its RMS is
/// the truth's there: the oracle scale (DS_ORACLE), which tells the per-region scale's error from
/// the synthesized pattern's.
cv::Mat oracleScaled(const cv::Mat& height, const cv::Mat& truth, const WrinkleSynthResult& r, int grow) {
    cv::Mat out = height.clone();
    const cv::Rect whole(0, 0, height.cols, height.rows);
    cv::Mat done = cv::Mat::zeros(height.size(), CV_8U);
    for (const auto& g : r.detect.regions) {
        const cv::Rect box = cv::Rect(g.box.x - grow, g.box.y - grow, g.box.width + 2 * grow, g.box.height + 2 * grow) & whole;
        if (box.empty()) continue;
        cv::Mat mask = cv::Mat::zeros(height.size(), CV_8U);
        mask(box) = r.detect.wrinkleMask(box) & ~done(box);
        done |= mask;
        if (cv::countNonZero(mask) == 0) continue;
        const HeightComparison hc = compareHeights(height, truth, mask);
        if (!(hc.synthRmsMm > 0)) continue;
        const cv::Mat scaled = height * (hc.trueRmsMm / hc.synthRmsMm);
        scaled.copyTo(out, mask);
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    int cases = 3;
    bool photoLook = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--photo-look") == 0) photoLook = true;
        else cases = std::atoi(argv[i]);
    }
    if (cases < 1) {
        std::fprintf(stderr, "usage: depth_scale_bench [CASES] [--photo-look]\n");
        return 2;
    }
    const int photos = photoLook ? 2 : 1;  // 0: the Lambertian render, 1: its photo-look re-shading
    const FaceModel model = loadDefaultFaceModel();
    Rig rig = model.rig;
    rig.names.clear();
    rig.deltas.clear();
    const ExemplarSet lps = ExemplarSet::load(findDefaultData(kDefaultExemplarsDir));
    double sums[2][3][3] = {};
    double oracleSums[2][3] = {}, falseSums[2][3] = {};
    double coverage[2] = {};  // the true furrows' share inside the detected neighbourhood (the compared pixels)
    const bool oracle = std::getenv("DS_ORACLE") != nullptr;
    std::printf("case photo | scale from shading + shading fit (default): RMS synth/true, corr | exemplar depth: RMS ratio, corr | "
                "scale only (no shading fit): RMS ratio, corr | true RMS mm\n");
    for (int c = 0; c < cases; ++c) {
        WrinkleFieldOptions wo;
        wo.minDepthMm = 0.3;
        wo.maxDepthMm = 1.0;
        wo.seed = 1 + std::uint64_t(c);
        const WrinkleField field = generateWrinkleField(rig.neutral, rig.landmarkVertices, wo);
        Camera cam;
        cam.intrinsics.width = 720;
        cam.intrinsics.height = 900;
        cam.intrinsics.fx = cam.intrinsics.fy = 1500;
        cam.intrinsics.cx = 359.5;
        cam.intrinsics.cy = 449.5;
        const char* yawEnv = std::getenv("DS_YAW");  // one yaw for every case (deg; a diagnostic of the pose's share)
        cam.worldToCamera = frontalHeadPose(rig, 0.55, yawEnv ? std::atof(yawEnv) : c % 2 ? 12.0 : -8.0, 4.0);
        RenderOptions ro;
        ro.heightMap = field.heightMm;
        WrinkleSynthInput in;
        in.image = render(rig.neutral, cam, ro).rgb;
        in.mesh = rig.neutral;
        in.mesh.normals.resize(0, 3);
        in.mapping = ImageMapping::throughCamera(cam);
        in.exemplars = lps;
        in.landmarkVertices = rig.landmarkVertices;
        RenderOptions plain;
        plain.specular = 0;
        const RenderResult clean = render(rig.neutral, cam, plain);
        const cv::Mat truth = heightInImage(rig.neutral, clean, field.heightMm);
        std::vector<cv::Mat> images{in.image};
        if (photoLook) {  // the furrowed surface re-shaded by an independent model (facelab/photo_look.hpp)
            CaptureOptions co;
            co.intrinsics = cam.intrinsics;
            co.render.heightMap = field.heightMm;
            co.depthNoise = false;
            co.rgbNoise = false;
            CaptureFrame fr = renderCapture(rig, Eigen::VectorXd(), cam.worldToCamera, co, 1 + std::uint64_t(c));
            fr.clean.normals = heightShadingNormals(rig.neutral, cam, fr.clean, field.heightMm);
            PhotoLookOptions lo;  // DS_LOOK_* (what of the photo look breaks the route): its knobs
            if (const char* e = std::getenv("DS_LOOK_SPEC")) lo.specular = lo.specularOily = std::atof(e);
            if (const char* e = std::getenv("DS_LOOK_GAMMA")) lo.gamma = std::atof(e);
            if (const char* e = std::getenv("DS_LOOK_BLOTCHES")) lo.blotches = std::atof(e);
            if (const char* e = std::getenv("DS_LOOK_SHADOW")) lo.shadow = std::atof(e);
            if (const char* e = std::getenv("DS_LOOK_NOISE")) lo.readNoise = lo.shotNoise = std::atof(e);
            if (const char* e = std::getenv("DS_LOOK_FILL")) lo.fillColor *= std::atof(e);
            if (std::getenv("DS_LOOK_WHITE_KEY")) lo.keyColor = Eigen::Vector3d(1, 1, 1);
            if (const char* e = std::getenv("DS_LOOK_EXPOSURE")) lo.exposure = std::atof(e);
            images.push_back(renderPhotoLook(fr, lo, 1 + std::uint64_t(c)));
            if (std::getenv("DS_DEBUG")) writeImage("ds_photolook" + std::to_string(c) + ".png", images.back());
        }
        cv::Mat lambertLines;  // the Lambertian run's kept lines (DS_LAMBERT_LINES)
        for (int ph = 0; ph < photos; ++ph) {
            if (ph == 0 && photoLook && std::getenv("DS_ONLY_LOOK") && !std::getenv("DS_LAMBERT_LINES")) continue;
            in.wrinkleMask = ph == 1 && std::getenv("DS_LAMBERT_LINES") ? lambertLines : cv::Mat();
            in.image = images[size_t(ph)];
            if (ph == 1 && std::getenv("DS_LINEARIZE")) {  // the photo look's gamma undone (a diagnostic)
                cv::Mat f;
                in.image.convertTo(f, CV_32F, 1.0 / 255.0);
                cv::pow(f, PhotoLookOptions{}.gamma, f);
                f.convertTo(in.image, CV_8U, 255.0);
            }
            double figures[3][3];
            for (int k = 0; k < 3; ++k) {
                if (k == 1 && std::getenv("DS_ONLY_SCALE")) {
                    for (int j = 0; j < 3; ++j) figures[1][j] = 0;
                    continue;
                }
                WrinkleSynthOptions o;
                o.synth.threads = 2;
                o.heightFromShading = k != 1;
                if (const char* e = std::getenv("DS_LIGHT")) o.light = parseLightMode(e);
                if (const char* e = std::getenv("DS_TEXTURE")) {  // the texture route with the synth module's measured options
                    if (std::atoi(e)) {
                        const double pitch = o.synth.inputMmPerPixel;
                        o.synth = recommendedSynthOptions(GradientKind::Luminance, lps, false, ExemplarGradients::Texture);
                        o.synth.inputMmPerPixel = pitch;
                        o.synth.threads = 2;
                        o.light = LightMode::Exemplar;
                    }
                }
                if (const char* e = std::getenv("DS_PITCH")) o.synth.inputMmPerPixel = std::atof(e);  // the synthesizer's belief
                if (const char* e = std::getenv("DS_PATCH")) o.synth.patchSize = std::atoi(e);
                if (const char* e = std::getenv("DS_LAMBDA")) o.synth.lambda = std::atof(e);
                if (const char* e = std::getenv("DS_PRIOR")) o.synth.gradientFit.priorWeight = std::atof(e);
                if (const char* e = std::getenv("DS_CG")) o.synth.gradientFit.cgIterations = std::atoi(e);
                if (const char* e = std::getenv("DS_GN")) o.synth.gradientFit.gaussNewtonSteps = std::atoi(e);
                if (const char* e = std::getenv("DS_GFIT")) o.synth.fitGradients = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_OPFIT")) o.synth.fitOperator = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_LEVELS")) o.synth.pyramidLevels = std::atoi(e);
                if (const char* e = std::getenv("DS_EM")) o.synth.emIterations = std::atoi(e);
                if (const char* e = std::getenv("DS_FLAT")) o.flattenRegions = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_TILE")) o.tilePx = std::atoi(e);
                if (const char* e = std::getenv("DS_SMOOTH")) o.photoSmoothMm = std::atof(e);
                if (const char* e = std::getenv("DS_ALONG")) o.photoAlongMm = std::atof(e);
                if (const char* e = std::getenv("DS_MAXSCALE")) o.shadingScale.maxScale = std::atof(e);
                if (const char* e = std::getenv("DS_MAXDEPTH")) o.shadingScale.maxDepthMm = std::atof(e);
                if (const char* e = std::getenv("DS_SS_HP")) o.shadingScale.highPassMm = std::atof(e);
                if (const char* e = std::getenv("DS_SS_LP")) o.shadingScale.lowPassMm = std::atof(e);
                if (const char* e = std::getenv("DS_SS_NL")) o.shadingScale.nonlinear = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SS_FIT"))
                    o.shadingScale.contrast = std::atoi(e) ? ShadingContrast::Fit : ShadingContrast::Std;
                if (const char* e = std::getenv("DS_SS_MESH")) o.shadingScale.meshShading = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SS_MINCORR")) o.shadingScale.minCorrelation = std::atof(e);
                if (const char* e = std::getenv("DS_SS_SHARE")) o.shadingScale.shareScale = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SFIT_MESH")) o.shadingFitOptions.meshShading = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SFIT_SHADE_DETAIL")) o.shadingFitOptions.shadeDetail = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SFIT_CLAMP")) o.shadingFitOptions.clampRange = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT")) o.shadingFit = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SPEC")) o.removeSpecular = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SPEC_GAMMA")) o.specular.gamma = std::atof(e);
                if (const char* e = std::getenv("DS_SPEC_SMOOTH")) o.specular.smoothPx = std::atof(e);
                if (const char* e = std::getenv("DS_SPEC_LOCAL")) o.specular.localSkinPx = std::atof(e);
                if (const char* e = std::getenv("DS_DEPTH_SKIN")) o.depthSkinColourPx = std::atof(e);
                if (const char* e = std::getenv("DS_SHADING_EDGES")) o.dropShadingEdges = std::atoi(e) != 0;
                if (const char* e = std::getenv("DS_SHADING_SHARE")) o.detect.maxShadingShare = std::atof(e);
                if (const char* e = std::getenv("DS_DETECT_ALONG")) o.detectAlongMm = std::atof(e);
                if (const char* e = std::getenv("DS_MIN_COHERENCE")) o.minLineCoherence = std::atof(e);
                if (const char* e = std::getenv("DS_MIN_CONTRAST")) o.detect.minLineContrast = std::atof(e);
                if (const char* e = std::getenv("DS_FAINT_ELONG")) o.detect.faintElongation = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_HIGHLIGHT")) o.shadingFitOptions.highlightSoftness = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_HP")) o.shadingFitOptions.highPassMm = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_LP")) o.shadingFitOptions.lowPassMm = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_DETAIL")) o.shadingFitOptions.detailMm = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_W")) o.shadingFitOptions.shadingWeight = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_PRIOR")) o.shadingFitOptions.priorWeight = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_SMOOTH")) o.shadingFitOptions.smoothWeight = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_GN")) o.shadingFitOptions.gaussNewtonSteps = std::atoi(e);
                if (const char* e = std::getenv("DS_SFIT_RIDGE")) o.shadingFitOptions.ridgeWeight = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_DETAIL_GAIN")) o.shadingFitOptions.detailGain = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_ALONG")) o.shadingFitOptions.alongWeight = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_ALONG_SIGMA")) o.shadingFitOptions.alongSigmaMm = std::atof(e);
                if (const char* e = std::getenv("DS_SFIT_MEASURED")) o.shadingFitOptions.measuredRegionsOnly = std::atoi(e) != 0;
                if (k == 2) o.shadingFit = false;
                if (std::getenv("DS_KNOWN_LIGHT")) {  // the render's light, in the camera frame
                    o.knownLight = true;
                    const RenderOptions ro0;
                    const DirectionalLight& dl = ro0.lights.front();
                    o.cameraLight.direction = dl.towardLight.normalized();
                    o.cameraLight.ambient = ro0.ambient / (ro0.ambient + dl.intensity);
                    if (ph == 1) {  // the photo look's key light; DS_KNOWN_AMBIENT its ambient share (default 0.15)
                        o.cameraLight.direction = PhotoLookOptions{}.keyDirection.normalized();
                        const char* e = std::getenv("DS_KNOWN_AMBIENT");
                        o.cameraLight.ambient = e ? std::atof(e) : 0.15;
                    }
                }
                const WrinkleSynthResult r = runWrinkleSynth(in, o);
                if (ph == 0 && k == 0) lambertLines = r.lineMask.clone();
                const HeightComparison hc = compareHeights(r.heightMm, truth, r.detect.wrinkleMask);
                if (k == 0 && std::getenv("DS_DEBUG")) {  // what limits the correlation
                    for (double sg : {1.0, 2.0, 3.0}) {
                        cv::Mat b;
                        cv::GaussianBlur(r.heightMm, b, cv::Size(), sg);
                        std::printf("    synth blurred %.0f px: corr %.3f\n", sg, compareHeights(b, truth, r.detect.wrinkleMask).correlation);
                    }
                    cv::Mat neg = cv::min(r.heightMm, 0.0f);
                    const HeightComparison hn = compareHeights(neg, truth, r.detect.wrinkleMask);
                    std::printf("    synth clipped at 0 (furrows only): corr %.3f, RMS ratio %.2f\n", hn.correlation,
                                hn.synthRmsMm / hn.trueRmsMm);
                    {
                        double lo, hi;
                        cv::minMaxLoc(truth, &lo, &hi, nullptr, nullptr, r.detect.wrinkleMask);
                        std::printf("    truth range in mask %.3f..%.3f mm\n", lo, hi);
                        cv::minMaxLoc(r.heightMm, &lo, &hi, nullptr, nullptr, r.detect.wrinkleMask);
                        std::printf("    synth range in mask %.3f..%.3f mm\n", lo, hi);
                    }
                    {  // registration: the best correlation over shifts of the synthesized height
                        double best = -2;
                        int bx = 0, by = 0;
                        for (int dy = -3; dy <= 3; ++dy)
                            for (int dx = -3; dx <= 3; ++dx) {
                                cv::Mat sh;
                                const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
                                cv::warpAffine(r.heightMm, sh, M, r.heightMm.size());
                                const double cc = compareHeights(sh, truth, r.detect.wrinkleMask).correlation;
                                if (cc > best) {
                                    best = cc;
                                    bx = dx;
                                    by = dy;
                                }
                            }
                        std::printf("    best shift (%d, %d) px: corr %.3f\n", bx, by, best);
                    }
                    {  // shape from the shading alone, on the true mesh view and light: the ceiling of shadingFit
                        const RenderOptions ro0;
                        const DirectionalLight& dl = ro0.lights.front();
                        Light tl;
                        tl.direction = dl.towardLight.normalized();
                        tl.ambient = ro0.ambient / (ro0.ambient + dl.intensity);
                        const cv::Mat m = r.detect.wrinkleMask;
                        const ShadingScale ts = heightScaleFromShading(in.image, truth, m, clean.depth, clean.normals,
                                                                       cam.intrinsics, tl, r.mmPerPixel, o.shadingScale);
                        std::printf("    true height's predicted vs photo contrast (true light): %s\n", ts.report().c_str());
                        if (std::getenv("DS_DEBUG_BANDS"))
                            for (int nl : {0, 1})
                            for (int fit : {0, 1})
                            for (double hp : {2.5, 5.0})
                                for (double lp : {0.0, 0.6, 1.2, 2.5}) {
                                    ShadingScaleOptions so = o.shadingScale;
                                    so.highPassMm = hp;
                                    so.lowPassMm = lp;
                                    so.nonlinear = nl != 0;
                                    so.contrast = fit ? ShadingContrast::Fit : ShadingContrast::Std;
                                    std::printf("      %s %s", nl ? "nonlinear" : "linear", fit ? "fit" : "std");
                                    const ShadingScale b = heightScaleFromShading(in.image, truth, m, clean.depth, clean.normals,
                                                                                  cam.intrinsics, tl, r.mmPerPixel, so);
                                    std::printf("      high-pass %.1f low-pass %.1f mm: %s\n", hp, lp, b.report().c_str());
                                }
                        for (double w : {1.0, 10.0, 100.0}) {
                            ShadingFitOptions fo = o.shadingFitOptions;
                            fo.shadingWeight = w;
                            fo.detailMm = 0.05;
                            fo.clampRange = 0;  // (the clamp is relative to the start's range: zero here)
                            const cv::Mat hs = fitHeightToShading(in.image, cv::Mat::zeros(truth.size(), CV_32F), m, clean.depth,
                                                                  clean.normals, cam.intrinsics, tl, r.mmPerPixel, fo);
                            const HeightComparison hh = compareHeights(hs, truth, m);
                            std::printf("    shading alone (true light, weight %.0f): corr %.3f, RMS ratio %.2f\n", w,
                                        hh.correlation, hh.synthRmsMm / hh.trueRmsMm);
                            if (w == 10.0 && !r.heightScales.empty())
                                writeImage("ds_shading" + std::to_string(c) + (ph ? "_look" : "") + ".png",
                                           heightComparisonPicture(in.image, truth, hs, cv::Mat(), r.heightScales[0].box, 300));
                        }
                    }
                    cv::Mat tb;
                    cv::GaussianBlur(truth, tb, cv::Size(), 2.0);
                    std::printf("    truth vs truth blurred 2 px: corr %.3f; mm/px %.3f; mask px %d, furrow coverage %.2f\n",
                                compareHeights(tb, truth, r.detect.wrinkleMask).correlation, r.mmPerPixel, hc.pixels, hc.furrowCoverage);
                    if (!r.heightScales.empty())
                        writeImage("ds_region" + std::to_string(c) + (ph ? "_look" : "") + ".png",
                                   heightComparisonPicture(in.image, truth, r.heightMm, cv::Mat(), r.heightScales[0].box, 300));
                    writeImage("ds_case" + std::to_string(c) + (ph ? "_look" : "") + ".png",
                               heightComparisonPicture(in.image, truth, r.heightMm, cv::Mat(), cv::Rect(), 480));
                }
                if (oracle) {  // each region's scale set to the truth's RMS there
                    const double oc =
                        compareHeights(oracleScaled(r.heightMm, truth, r, o.displace.neighbourhoodPx + 2), truth, r.detect.wrinkleMask)
                            .correlation;
                    oracleSums[ph][k] += oc;
                    std::printf("    column %d oracle per-region scale: corr %.3f (as run %.3f)\n", k, oc, hc.correlation);
                    // the regions without a true furrow (true RMS < 0.03 mm) set to 0: what a perfect false-detection filter gains
                    cv::Mat zeroed = r.heightMm.clone();
                    cv::Mat done = cv::Mat::zeros(truth.size(), CV_8U);
                    for (const auto& h : r.heightScales) {
                        cv::Mat m = cv::Mat::zeros(truth.size(), CV_8U);
                        m(h.box) = r.detect.wrinkleMask(h.box) & ~done(h.box);
                        done |= m;
                        if (compareHeights(r.heightMm, truth, m).trueRmsMm < 0.03) zeroed.setTo(0, m);
                    }
                    const double zc = compareHeights(zeroed, truth, r.detect.wrinkleMask).correlation;
                    falseSums[ph][k] += zc;
                    std::printf("    column %d false regions zeroed (oracle): corr %.3f\n", k, zc);
                }
                figures[k][0] = hc.synthRmsMm / std::max(1e-9, hc.trueRmsMm);
                figures[k][1] = hc.correlation;
                figures[k][2] = hc.trueRmsMm;
                if (k == 0) coverage[ph] += hc.furrowCoverage;
                for (int j = 0; j < 3; ++j) sums[ph][k][j] += figures[k][j];
                if (k == 0)
                    std::printf("    %s light: %s; %s\n", ph ? "photo-look" : "Lambertian", r.light.report().c_str(), r.highlights.c_str());
                if (k == 0 && std::getenv("DS_DEBUG")) {  // the regions on the photo: green with a true furrow, red without
                    cv::Mat pic = in.image.clone();
                    cv::Mat done = cv::Mat::zeros(truth.size(), CV_8U);
                    for (const auto& h : r.heightScales) {
                        cv::Mat m = cv::Mat::zeros(truth.size(), CV_8U);
                        m(h.box) = r.detect.wrinkleMask(h.box) & ~done(h.box);
                        done |= m;
                        const bool real = compareHeights(r.heightMm, truth, m).trueRmsMm >= 0.03;
                        cv::rectangle(pic, h.box, real ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 255), 1);
                    }
                    pic.setTo(cv::Scalar(255, 255, 0), r.lineMask);
                    writeImage("ds_boxes" + std::to_string(c) + (ph ? "_look" : "") + ".png", pic);
                }
                if (k == 0 && std::getenv("DS_SHARES")) {  // each kept line's mesh-shading share, by region, with the truth's label
                    const Light& L = r.light.light;
                    const double a = std::clamp(L.ambient, 0.0, 0.95);
                    cv::Mat S(truth.size(), CV_32F, cv::Scalar(0));
                    for (int y = 0; y < S.rows; ++y)
                        for (int x = 0; x < S.cols; ++x) {
                            const cv::Vec3f nv = clean.normals.at<cv::Vec3f>(y, x);
                            const Eigen::Vector3d n(nv[0], nv[1], nv[2]);
                            if (n.norm() > 0.5)
                                S.at<float>(y, x) = float(a + (1 - a) * std::max(0.05, n.normalized().dot(L.direction.normalized())));
                        }
                    const std::vector<double> sh = lineShadingShares(in.image, S, r.detect.keptLines);
                    const cv::Mat dirs = lineDirections(luminance(in.image), 1.0, 3.0);
                    for (size_t li = 0; li < r.detect.keptLines.size(); ++li) {
                        const EdgeLine& l = r.detect.keptLines[li];
                        cv::Mat m = cv::Mat::zeros(truth.size(), CV_8U);
                        for (const auto& p : l.points) m.at<uchar>(p) = 255;
                        cv::dilate(m, m, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(11, 11)));
                        const double tr = compareHeights(truth, truth, m).trueRmsMm;
                        double coh = 0;
                        for (const auto& p : l.points) coh += dirs.at<cv::Vec3f>(p)[2];
                        coh /= std::max<size_t>(1, l.points.size());
                        std::printf("    line at %d,%d %dx%d, %d px, elong %.1f, contrast %.2f, coherence %.2f: mesh-shading share %.2f; true RMS %.3f mm %s\n",
                                    l.box.x, l.box.y, l.box.width, l.box.height, l.length(), l.elongation, l.contrast, coh, sh[li], tr,
                                    tr < 0.03 ? "FALSE" : "");
                    }
                }
                if (k == 0 || k == 2) {  // per region (k 2: the same regions without the shading fit)
                    cv::Mat done = cv::Mat::zeros(truth.size(), CV_8U);
                    for (const auto& h : r.heightScales) {
                        cv::Mat m = cv::Mat::zeros(truth.size(), CV_8U);
                        m(h.box) = r.detect.wrinkleMask(h.box) & ~done(h.box);
                        done |= m;
                        const HeightComparison hr = compareHeights(r.heightMm, truth, m);
                        std::printf("    %sregion %d,%d %dx%d: %s; here corr %.3f, RMS %.3f / true %.3f mm\n", k ? "scale-only " : "",
                                    h.box.x, h.box.y,
                                    h.box.width, h.box.height, h.scale.report().c_str(), hr.correlation, hr.synthRmsMm,
                                    hr.trueRmsMm);
                    }
                }
            }
            std::printf("%4d %s | %.2f, %.3f | %.2f, %.3f | %.2f, %.3f | %.3f\n", c, ph ? "photo-look" : "Lambertian",
                        figures[0][0], figures[0][1], figures[1][0], figures[1][1], figures[2][0], figures[2][1], figures[0][2]);
        }
    }
    for (int ph = 0; ph < photos; ++ph)
        std::printf("\n%s, mean of %d cases: scale from shading RMS ratio %.2f (target 0.8-1.25), corr %.3f (target >= 0.7); "
                    "exemplar depth RMS ratio %.2f, corr %.3f; scale only (no shading fit) RMS ratio %.2f, corr %.3f\n",
                    ph ? "photo-look (independent shading)" : "Lambertian (self-check)", cases, sums[ph][0][0] / cases,
                    sums[ph][0][1] / cases, sums[ph][1][0] / cases, sums[ph][1][1] / cases, sums[ph][2][0] / cases,
                    sums[ph][2][1] / cases);
    for (int ph = 0; ph < photos; ++ph)
        std::printf("%s: mean furrow coverage of the detected neighbourhood %.3f\n", ph ? "photo-look" : "Lambertian", coverage[ph] / cases);
    if (oracle)
        for (int ph = 0; ph < photos; ++ph)
            std::printf("%s, oracle per-region scale (DS_ORACLE): corr %.3f (default) | %.3f (exemplar depth) | %.3f (scale only)\n",
                        ph ? "photo-look" : "Lambertian", oracleSums[ph][0] / cases, oracleSums[ph][1] / cases,
                        oracleSums[ph][2] / cases);
    if (oracle)
        for (int ph = 0; ph < photos; ++ph)
            std::printf("%s, false regions (true RMS < 0.03 mm) zeroed (DS_ORACLE): corr %.3f (default) | %.3f (scale only)\n",
                        ph ? "photo-look" : "Lambertian", falseSums[ph][0] / cases, falseSums[ph][2] / cases);
    return 0;
}
