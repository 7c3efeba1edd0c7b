// Benchmark of the morphable face fit (model/face_fit.hpp) on face-lab renders of random
// ICT-FaceKit identities (the repository's data/ict_face.wfm) at up to +-30 deg yaw:
// dlib's 68 landmarks on the render, then the fit; the figure is the mean vertex error
// of the fitted face after a similarity alignment (mm), beside the generic neutral's error
// (the mean face, same alignment) measured on the same cases. Issue 21 target: <= 2 mm.
// The fit gets the render itself (FaceFitOptions::image: its shading, and its outline when
// FIT_OUTLINE_W > 0); --no-photo gives it the landmarks only (the earlier fit).
// Usage: face_fit_bench [CASES] [--no-contour] [--no-photo] [--depth] [--seed N] [--save] [--photo-look]
// --photo-look: the renders re-shaded by facelab/photo_look.hpp (varying albedo, beard and
// brows, red lips, Blinn-Phong highlights, a coloured fill light, a soft shadow, gamma, a
// textured grey background, sensor noise), not the Lambertian one-albedo face-lab shading.
// Each case line gives dlib's inner-landmark error: the RMS distance (% of the face width) of
// its points 17-67 from the true face's detector vertices projected by the true camera.
// Environment (diagnostics): FIT_NO_EXPR, FIT_ID_SIGMA, FIT_ID_NOISE=1 (FaceFitOptions::identityFromNoise:
// the identity prior from the landmarks' measured noise), FIT_ID_MODEL_SIGMA, FIT_EXPR_SIGMA, FIT_LM_SIGMA, FIT_JAW,
// FIT_BROW, FIT_FOCAL, FIT_KNOWN_FOCAL, FIT_OUTER, FIT_IDENTITY_ONLY (score the identity only),
// FIT_CALIBRATE=N (re-calibrate the detector vertices on N renders; FIT_CALIBRATE_YAW,
// FIT_CALIBRATE_PHOTO (photo-look renders), FIT_SPREAD_WEIGHTS=floor_mm; also used by
// FIT_PHOTO), FIT_DROP=A-B (landmarks A..B weight 0), FIT_TRUE_LM=sigma_px
// (oracle: the true projections of the model's landmark vertices plus noise instead of dlib),
// FIT_ORACLE_INNER (oracle: the inner landmarks 17-67 exact, the true face's detector vertices
// projected; the jaw dlib's), FIT_STATS (the error per face region (nearest landmark group;
// the neck 5 mm below the chin and the scalp 25 mm above the brows apart), its along-view part, beside
// the mean face's; dlib's mean offset and RMS per landmark from the true detector vertices),
// FIT_DEBUG (per-landmark residuals), FIT_PHOTO=path (a real photo's landmark RMS, and how far
// the fits of the photo mirrored and at half size lie from it), FIT_OUTLINE_W, FIT_OUTLINE_TRIM,
// FIT_OUTLINE_SEARCH, FIT_OUTLINE_SMOOTH, FIT_OUTLINE_HEAD (the whole head's outline),
// FIT_OUTLINE_NECK (OutlineRegion::FaceAndNeck), FIT_OUTLINE_COLOUR=1 (FaceFitOptions::outlineColour),
// FIT_SHADING_W, FIT_SHADING_SMOOTH, FIT_SHADING_N, FIT_SHADING_ALBEDO, FIT_SHADING_TRIM, FIT_SHADING_CHANNEL,
// FIT_MIRROR=0 (DlibLandmarkOptions::mirrorAverage off; on by default, as in wrinkle-synth run), FIT_JITTER=N, FIT_JITTER_SCALE (boxJitter,
// boxJitterScale), FIT_ROBUST=c, FIT_ROBUST_ROUNDS=n (FaceFitOptions::landmarkRobust, robustRounds),
// FIT_SPREAD=1|2|3 (FaceFitOptions::mirrorSpreadWeighting PerLandmark | PerImage | PerImageAllTerms).
#include <Eigen/Geometry>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>
#include <opencv2/imgproc.hpp>

#include "model/detail_outline.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/landmark_calibration.hpp"
#include "wrinkle/facelab/photo_look.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/model/face_fit.hpp"

using namespace wrinkle;

namespace {

// The photo terms' knobs from the environment (FIT_SHADING_*, FIT_OUTLINE_*), one list for the
// render cases and the real-photo mode.
void applyPhotoTermEnv(FaceFitOptions& fo) {
    if (const char* e = std::getenv("FIT_OUTLINE_W")) fo.outlineWeight = std::atof(e);
    if (const char* e = std::getenv("FIT_SHADING_W")) fo.shadingWeight = std::atof(e);
    if (const char* e = std::getenv("FIT_SHADING_SMOOTH")) fo.shadingSmooth = std::atof(e);
    if (const char* e = std::getenv("FIT_SHADING_N")) fo.shadingSamples = std::atoi(e);
    if (const char* e = std::getenv("FIT_SHADING_ALBEDO")) fo.shadingAlbedoSmooth = std::atof(e);
    if (const char* e = std::getenv("FIT_SHADING_TRIM")) fo.shadingHighlightTrim = std::atof(e);
    if (const char* e = std::getenv("FIT_SHADING_CHANNEL")) fo.shadingChannel = std::atoi(e);
    if (const char* e = std::getenv("FIT_SHADING_NECK")) fo.shadingNeck = std::atof(e);
    if (const char* e = std::getenv("FIT_OUTLINE_TRIM")) fo.outlineTrim = std::atof(e);
    if (const char* e = std::getenv("FIT_OUTLINE_SEARCH")) fo.outlineSearch = std::atof(e);
    if (const char* e = std::getenv("FIT_OUTLINE_SMOOTH")) fo.outlineSmooth = std::atof(e);
    if (std::getenv("FIT_OUTLINE_HEAD")) fo.outlineRegion = OutlineRegion::Head;
    if (std::getenv("FIT_OUTLINE_NECK")) fo.outlineRegion = OutlineRegion::FaceAndNeck;
    if (const char* e = std::getenv("FIT_OUTLINE_COLOUR")) fo.outlineColour = std::atoi(e) != 0;
}

// The fit's other knobs from the environment (priors, landmark noise, iterations), one list for
// the render cases and the real-photo mode.
void applyFitEnv(FaceFitOptions& fo) {
    if (const char* e = std::getenv("FIT_ID_SIGMA")) fo.identitySigma = std::atof(e);
    if (const char* e = std::getenv("FIT_ID_NOISE")) fo.identityFromNoise = std::atoi(e) != 0;
    if (const char* e = std::getenv("FIT_ID_MODEL_SIGMA")) fo.identityModelSigma = std::atof(e);
    if (const char* e = std::getenv("FIT_EXPR_SIGMA")) fo.expressionSigma = std::atof(e);
    if (const char* e = std::getenv("FIT_NO_EXPR")) fo.fitExpressions = std::atoi(e) == 0;
    if (const char* e = std::getenv("FIT_LM_SIGMA")) fo.landmarkSigma = std::atof(e);
    if (const char* e = std::getenv("FIT_JAW")) fo.jawWeight = std::atof(e);
    if (const char* e = std::getenv("FIT_BROW")) fo.browWeight = std::atof(e);
    if (const char* e = std::getenv("FIT_OUTER")) fo.outerIterations = std::atoi(e);
    if (const char* e = std::getenv("FIT_FOCAL")) fo.fitFocal = std::atoi(e) != 0;
    if (const char* e = std::getenv("FIT_ROBUST")) fo.landmarkRobust = std::atof(e);
    if (const char* e = std::getenv("FIT_ROBUST_ROUNDS")) fo.robustRounds = std::atoi(e);
    if (const char* e = std::getenv("FIT_SPREAD"))  // 1 per landmark, 2 per image (FaceFitOptions::mirrorSpreadWeighting)
        fo.mirrorSpreadWeighting = std::atoi(e) == 1   ? MirrorSpreadWeighting::PerLandmark
                                   : std::atoi(e) == 2 ? MirrorSpreadWeighting::PerImage
                                   : std::atoi(e) == 3 ? MirrorSpreadWeighting::PerImageAllTerms
                                                       : MirrorSpreadWeighting::Off;
}

/// The outline matches at the fit's end (the fit's own region): vertex (yellow) to photo edge (magenta).
void drawOutline(cv::Mat& img, const FaceFitOptions& fo, const FaceModel& model, const FaceFit& fit, const FaceLandmarks& lm) {
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    const Eigen::MatrixX3d V = fit.mesh.vertices * (mm / 1000.0);
    const detail::OutlineEdges edges(fo.image, model.rig.neutral, detail::outlineRegion(model, fo.outlineRegion),
                                     fo.outlineSmooth * lm.faceWidth(), lm.faceBox, 0.5, fo.outlineColour);
    Eigen::MatrixX3d camV(V.rows(), 3);
    for (Eigen::Index v = 0; v < V.rows(); ++v) camV.row(v) = (fit.camera.worldToCamera * V.row(v).transpose()).transpose();
    for (const auto& m : edges.match(camV, fit.camera.intrinsics, fo.outlineSearch * lm.faceWidth())) {
        const Eigen::Vector2d p = fit.camera.intrinsics.project(camV.row(m.vertex).transpose());
        cv::line(img, cv::Point2f(float(p.x()), float(p.y())), cv::Point2f(float(m.edge.x()), float(m.edge.y())),
                 cv::Scalar(255, 0, 255));
        cv::circle(img, cv::Point2f(float(p.x()), float(p.y())), 1, cv::Scalar(0, 255, 255), -1);
    }
}

}  // namespace

int main(int argc, char** argv) {
    int cases = 12;
    bool contour = true, depth = false, save = false, photoTerms = true, photoLook = false;
    unsigned seed = 21;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--no-contour")) contour = false;
        else if (!std::strcmp(argv[i], "--no-photo")) photoTerms = false;
        else if (!std::strcmp(argv[i], "--depth")) depth = true;
        else if (!std::strcmp(argv[i], "--save")) save = true;
        else if (!std::strcmp(argv[i], "--photo-look")) photoLook = true;
        else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = unsigned(std::atoi(argv[++i]));
        else cases = std::atoi(argv[i]);
    }
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    DlibLandmarkOptions dlibOptions;
    dlibOptions.mirrorAverage = true;  // as `wrinkle-synth run` detects by default (FIT_MIRROR=0: one pass)
    if (const char* e = std::getenv("FIT_MIRROR")) dlibOptions.mirrorAverage = std::atoi(e) != 0;
    if (const char* e = std::getenv("FIT_JITTER")) dlibOptions.boxJitter = std::atoi(e);
    if (const char* e = std::getenv("FIT_JITTER_SCALE")) dlibOptions.boxJitterScale = std::atof(e);
    DlibLandmarkDetector dlib(dlibOptions);
    std::vector<int> calibrated;
    std::vector<double> spreadWeights;
    if (const char* e = std::getenv("FIT_CALIBRATE")) {  // re-calibrate the detector's vertices (the library's way)
        LandmarkCalibrationOptions lo;
        lo.renders = std::atoi(e);
        lo.seed = seed + 1000;
        if (const char* y = std::getenv("FIT_CALIBRATE_YAW")) lo.maxYawDeg = std::atof(y);
        if (std::getenv("FIT_CALIBRATE_PHOTO")) lo.photoLook = true;
        const LandmarkCalibration cal = calibrateDetectorLandmarks(model, dlib, lo);
        calibrated = cal.vertices;
        if (const char* w = std::getenv("FIT_SPREAD_WEIGHTS")) {  // weight = (floor / max(spread, floor))^power
            const double floorMm = std::atof(w);
            spreadWeights.assign(68, 1.0);
            for (int i = 17; i < 68; ++i) spreadWeights[size_t(i)] = floorMm / std::max(floorMm, cal.spreadMm[size_t(i)]);
            for (int i = 17; i < 68; ++i) std::printf("%d:%.1f ", i, cal.spreadMm[size_t(i)]);
            std::printf("\n");
        }
        std::printf("calibrated landmark vertices: %s\n", cal.report().c_str());
    }
    // a real photo (e.g. ../shared/data/photos/biden.jpg): the fit's landmark RMS and an
    // overlay (green dlib, blue the fitted vertices) in face_fit_photo.png
    if (const char* photo = std::getenv("FIT_PHOTO")) {
        FaceModel pm = model;
        if (!calibrated.empty()) pm.detectorLandmarkVertices = calibrated;
        const cv::Mat img = readColorImage(photo);
        const FaceLandmarks lm = dlib.detect(img);
        if (!lm.found()) {
            std::printf("%s: %s\n", photo, lm.reason.c_str());
            return 1;
        }
        // stability without ground truth: the same photo mirrored (dlib run again) and at half
        // size; the fitted faces' aligned distance to the original's (mm, mirrored through x)
        cv::Mat mirrored, half;
        cv::flip(img, mirrored, 1);
        cv::resize(img, half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
        const FaceLandmarks lmMirrored = dlib.detect(mirrored), lmHalf = dlib.detect(half);
        for (const FaceLandmarks* l : {&lm, &lmHalf, &lmMirrored}) {  // the mirror spread (FIT_SPREAD's noise measure)
            if (l->mirrorSpread.size() != 68) continue;
            double sq = 0, jawSq = 0;
            for (int i = 0; i < 68; ++i) (i < 17 ? jawSq : sq) += double(l->mirrorSpread[size_t(i)]) * l->mirrorSpread[size_t(i)];
            std::printf("mirror spread (direct vs mirrored dlib run): RMS inner %.2f px, jaw %.2f px; face width %.0f px\n",
                        std::sqrt(sq / 51), std::sqrt(jawSq / 17), l->faceWidth());
        }
        for (const int mode : {1, 2}) {
            if (!lmMirrored.found() || !lmHalf.found()) break;
            auto run = [&](const cv::Mat& im, const FaceLandmarks& l) {
                FaceFitOptions fo;
                if (mode == 2) fo.image = im;
                applyFitEnv(fo);
                applyPhotoTermEnv(fo);
                return fitFaceModel(pm, l, im.size(), fo);
            };
            const FaceFit a = run(img, lm), b = run(half, lmHalf), c = run(mirrored, lmMirrored);
            // the model is near mirror-symmetric: compare shapes through the nearest mirrored vertex
            const Eigen::MatrixX3d& N = model.rig.neutral.vertices;
            static std::vector<int> mirror;
            if (mirror.empty())
                for (Eigen::Index v = 0; v < N.rows(); ++v) {
                    const Eigen::RowVector3d q(-N(v, 0), N(v, 1), N(v, 2));
                    Eigen::Index best;
                    (N.rowwise() - q).rowwise().squaredNorm().minCoeff(&best);
                    mirror.push_back(int(best));
                }
            Eigen::MatrixX3d cm(N.rows(), 3);
            for (Eigen::Index v = 0; v < N.rows(); ++v) cm.row(v) = c.mesh.vertices.row(mirror[size_t(v)]).cwiseProduct(Eigen::RowVector3d(-1, 1, 1));
            std::printf("%s: half size %.2f mm, mirrored %.2f mm from the full-size fit (RMS px %.2f / %.2f / %.2f)\n",
                        mode == 2 ? "landmarks + photo (shading, outline as set)" : "landmarks (jaw contour)",
                        mm * alignedMeanVertexError(b.mesh.vertices, a.mesh.vertices),
                        mm * alignedMeanVertexError(cm, a.mesh.vertices), a.rmsPx, b.rmsPx, c.rmsPx);
        }
        for (const int mode : {0, 1, 2}) {  // no contour, jaw contour, jaw contour + the photo (shading, outline)
            FaceFitOptions fo;
            fo.contour = mode > 0;
            if (mode == 2) fo.image = img;
            applyFitEnv(fo);
            applyPhotoTermEnv(fo);
            const FaceFit fit = fitFaceModel(pm, lm, img.size(), fo);
            const char* names[] = {"no contour", "jaw contour", "jaw contour + photo"};
            std::printf("%s (%s): %s\n", photo, names[mode], fit.report().c_str());
            cv::Mat out = img.clone();
            const Eigen::MatrixX3d V = fit.mesh.vertices * (mm / 1000.0);
            if (mode == 2) drawOutline(out, fo, pm, fit, lm);
            for (int i = 0; i < 68; ++i) {
                Eigen::Vector2d p;
                fit.camera.projectWorld(V.row(fit.landmarkVertices[size_t(i)]).transpose(), p);
                cv::circle(out, lm.points[size_t(i)], 3, cv::Scalar(0, 255, 0), -1);
                cv::circle(out, cv::Point2f(float(p.x()), float(p.y())), 3, cv::Scalar(255, 0, 0), -1);
            }
            cv::Rect box = cv::boundingRect(lm.points);
            box = cv::Rect(box.x - box.width / 4, box.y - box.height / 4, box.width * 3 / 2, box.height * 3 / 2) &
                  cv::Rect(0, 0, out.cols, out.rows);
            writeImage("face_fit_photo" + std::to_string(mode) + ".png", out(box).clone());
        }
        return 0;
    }
    if (std::getenv("FIT_DEBUG") && model.detectorLandmarkVertices.size() == 68) {
        std::printf("model %d vertices; detector vs model landmark vertex (mm):\n", model.numVertices());
        for (int i = 0; i < 68; ++i) {
            const Eigen::Vector3d a = model.rig.neutral.vertices.row(model.rig.landmarkVertices[size_t(i)]),
                                  b = model.rig.neutral.vertices.row(model.detectorLandmarkVertices[size_t(i)]);
            std::printf("  %2d: %5.1f (%5.1f %5.1f %5.1f)%s", i, mm * (a - b).norm(), mm * (b - a).x(), mm * (b - a).y(),
                        mm * (b - a).z(), i % 4 == 3 ? "\n" : "");
        }
    }
    std::mt19937 rng(seed), noiseRng(seed + 7);
    std::normal_distribution<double> normal(0.0, 1.0);
    std::uniform_real_distribution<double> yawDist(-30.0, 30.0), pitchDist(-8.0, 8.0);
    // the face's front (vertices whose neutral normal faces forward): what a photo shows
    std::vector<int> front;
    for (int v = 0; v < model.numVertices(); ++v)
        if (model.rig.neutral.normals(v, 2) > 0.3) front.push_back(v);
    std::vector<Eigen::Vector2d> lmSum(68, Eigen::Vector2d::Zero());
    std::vector<double> lmSq(68, 0.0);
    int lmCount = 0;
    // FIT_STATS regions: each vertex to the landmark group nearest on the mean face (jaw,
    // brows, nose, eyes, mouth), vertices facing away from the front as "side/back"
    // (and, apart from those, the neck: 5 mm below the chin landmark; the scalp: 25 mm above the brows)
    const char* regionNames[] = {"jaw", "brows", "nose", "eyes", "mouth", "side/back", "neck", "scalp"};
    constexpr int kRegions = 8;
    std::vector<int> region(size_t(model.numVertices()));
    {
        const std::vector<int>& dv = model.detectorLandmarkVertices.size() == 68 ? model.detectorLandmarkVertices
                                                                               : model.rig.landmarkVertices;
        for (int v = 0; v < model.numVertices(); ++v) {
            double best = 1e30;
            int bi = 0;
            for (int i = 0; i < 68; ++i) {
                const double d = (model.rig.neutral.vertices.row(v) - model.rig.neutral.vertices.row(dv[size_t(i)])).squaredNorm();
                if (d < best) best = d, bi = i;
            }
            region[size_t(v)] = model.rig.neutral.normals(v, 2) <= 0.3 ? 5 : bi < 17 ? 0 : bi < 27 ? 1 : bi < 36 ? 2 : bi < 48 ? 3 : 4;
            const double y = model.rig.neutral.vertices(v, 1);
            if (y < model.rig.neutral.vertices(dv[8], 1) - 5.0 / mm) region[size_t(v)] = 6;
            if (y > model.rig.neutral.vertices(dv[19], 1) + 25.0 / mm) region[size_t(v)] = 7;
        }
    }
    std::vector<double> regSum(kRegions, 0.0), regDepth(kRegions, 0.0), regMeanSum(kRegions, 0.0);
    std::vector<int> regCount(kRegions, 0);
    double sumFit = 0, sumMean = 0, sumFitFront = 0, sumMeanFront = 0, sumRms = 0, sumSec = 0;
    int used = 0, missed = 0;
    std::printf("case  yaw   pitch  dlib | fitted mm (front)  | mean face mm (front) | RMS px  focal px (true)  s  dlib inner error (RMS, %% of face width)\n");
    for (int c = 0; c < cases; ++c) {
        Eigen::VectorXd id(model.numIdentityModes());
        for (int k = 0; k < id.size(); ++k) id[k] = normal(rng);
        const double yaw = yawDist(rng), pitch = pitchDist(rng);
        const Rig person = model.person(id);
        CaptureOptions co;
        co.intrinsics.width = 720;
        co.intrinsics.height = 900;
        co.intrinsics.fx = co.intrinsics.fy = 1300;
        co.intrinsics.cx = 359.5;
        co.intrinsics.cy = 449.5;
        co.depthNoise = true;
        const CaptureFrame f =
            renderCapture(person, Eigen::VectorXd::Zero(person.numShapes()), frontalHeadPose(person, 0.6, yaw, pitch), co,
                          seed * 100 + unsigned(c));
        const cv::Mat rgb = photoLook ? renderPhotoLook(f, {}, seed * 100 + unsigned(c)) : f.rgb;
        if (save) writeImage("face_fit_case" + std::to_string(c) + ".png", rgb);
        FaceLandmarks lm = dlib.detect(rgb);
        // oracle (FIT_TRUE_LM=sigma px): the true projections of the model's own landmark
        // vertices plus Gaussian noise, no contour matching: what the model allows
        const char* trueLm = std::getenv("FIT_TRUE_LM");
        if (trueLm && lm.found()) {
            std::normal_distribution<double> noise(0.0, std::atof(trueLm));
            for (int i = 0; i < 68; ++i)
                lm.points[size_t(i)] = cv::Point2f(float(f.landmarks[size_t(i)].x() + noise(noiseRng)),
                                                   float(f.landmarks[size_t(i)].y() + noise(noiseRng)));
        }
        // the detector vertices of the true face, projected by the true camera: where a perfect
        // detector (of the calibrated convention) would put the 68 points
        std::vector<Eigen::Vector2d> truePx;
        {
            const std::vector<int>& dv = !calibrated.empty()                          ? calibrated
                                         : model.detectorLandmarkVertices.size() == 68 ? model.detectorLandmarkVertices
                                                                                       : model.rig.landmarkVertices;
            for (int i = 0; i < 68; ++i) truePx.push_back(f.intrinsics.project(f.cameraVertices.row(dv[size_t(i)]).transpose()));
        }
        double dlibInnerPct = 0;
        if (lm.found()) {
            for (int i = 17; i < 68; ++i)
                dlibInnerPct += (Eigen::Vector2d(lm.points[size_t(i)].x, lm.points[size_t(i)].y) - truePx[size_t(i)]).squaredNorm();
            dlibInnerPct = 100 * std::sqrt(dlibInnerPct / 51) / lm.faceWidth();
        }
        if (lm.found() && std::getenv("FIT_STATS")) {
            const double w = lm.faceWidth();
            for (int i = 0; i < 68; ++i) {
                const Eigen::Vector2d d = (Eigen::Vector2d(lm.points[size_t(i)].x, lm.points[size_t(i)].y) - truePx[size_t(i)]) / w;
                lmSum[size_t(i)] += d;
                lmSq[size_t(i)] += d.squaredNorm();
            }
            ++lmCount;
        }
        if (lm.found() && std::getenv("FIT_ORACLE_INNER"))  // inner landmarks exact, the jaw dlib's
            for (int i = 17; i < 68; ++i) lm.points[size_t(i)] = cv::Point2f(float(truePx[size_t(i)].x()), float(truePx[size_t(i)].y()));
        if (!lm.found()) {
            std::printf("%4d %5.1f %5.1f  miss (%s)\n", c, yaw, pitch, lm.reason.c_str());
            ++missed;
            continue;
        }
        if (save) {
            cv::Mat img = rgb.clone();
            for (int i = 0; i < 68; ++i) {
                cv::circle(img, lm.points[size_t(i)], 2, cv::Scalar(0, 255, 0), -1);
                cv::circle(img, cv::Point2f(float(f.landmarks[size_t(i)].x()), float(f.landmarks[size_t(i)].y())), 2,
                           cv::Scalar(0, 0, 255), -1);
            }
            writeImage("face_fit_lm" + std::to_string(c) + ".png", img);
        }
        FaceFitOptions fo;
        fo.contour = contour;
        applyFitEnv(fo);
        fo.landmarkWeights = spreadWeights;
        if (photoTerms) fo.image = rgb;
        applyPhotoTermEnv(fo);
        if (const char* e = std::getenv("FIT_DROP")) {  // FIT_DROP=A-B: landmarks A..B get weight 0
            int a = 0, b = -1;
            std::sscanf(e, "%d-%d", &a, &b);
            if (fo.landmarkWeights.empty()) fo.landmarkWeights.assign(68, 1.0);
            for (int i = a; i <= b && i < 68; ++i) fo.landmarkWeights[size_t(i)] = 0;
        }
        if (depth) {  // an RGB-D frame comes with its camera: the depth camera's focal length is known
            fo.depth = f.depth;
            fo.focalPx = co.intrinsics.fx;
            fo.fitFocal = false;
        }
        if (std::getenv("FIT_KNOWN_FOCAL")) {
            fo.focalPx = co.intrinsics.fx;
            fo.fitFocal = false;
        }
        FaceModel m2 = model;
        if (!calibrated.empty()) m2.detectorLandmarkVertices = calibrated;  // what fitFaceModel matches
        if (trueLm) {
            m2.detectorLandmarkVertices.clear();
            fo.contour = false;
        }
        const FaceFit fit = fitFaceModel(m2, lm, rgb.size(), fo);
        if (save) {
            cv::Mat img = rgb.clone();
            const Eigen::MatrixX3d V = fit.mesh.vertices * (mm / 1000.0);
            for (int i = 0; i < 68; ++i) {
                Eigen::Vector2d p;
                fit.camera.projectWorld(V.row(fit.landmarkVertices[size_t(i)]).transpose(), p);
                cv::circle(img, lm.points[size_t(i)], 2, cv::Scalar(0, 255, 0), -1);
                cv::circle(img, cv::Point2f(float(p.x()), float(p.y())), 2, cv::Scalar(255, 0, 0), -1);
            }
            if (!fo.image.empty()) drawOutline(img, fo, model, fit, lm);
            writeImage("face_fit_result" + std::to_string(c) + ".png", img);
        }
        if (std::getenv("FIT_DEBUG")) {
            const Eigen::MatrixX3d V = fit.mesh.vertices * (mm / 1000.0);
            for (int i = 0; i < 68; ++i) {
                Eigen::Vector2d p;
                fit.camera.projectWorld(V.row(fit.landmarkVertices[size_t(i)]).transpose(), p);
                std::printf("  lm %2d: %5.1f px%s", i, (p - Eigen::Vector2d(lm.points[size_t(i)].x, lm.points[size_t(i)].y)).norm(),
                            i % 6 == 5 ? "\n" : "");
            }
            std::printf("\n");
        }
        const Eigen::MatrixX3d& truth = person.neutral.vertices;
        // the fitted face as the fit left it (identity + expressions; the true face is neutral)
        const Eigen::MatrixX3d fitted = std::getenv("FIT_IDENTITY_ONLY") ? model.shape(fit.identity, Eigen::VectorXd())
                                                                         : fit.mesh.vertices;
        const double eFit = mm * alignedMeanVertexError(fitted, truth), eMean = mm * alignedMeanVertexError(model.rig.neutral.vertices, truth);
        const double eFitF = mm * alignedMeanVertexError(fitted, truth, front),
                     eMeanF = mm * alignedMeanVertexError(model.rig.neutral.vertices, truth, front);
        std::printf("%4d %5.1f %5.1f  ok   | %6.2f (%5.2f)     | %6.2f (%5.2f)       | %5.2f  %6.0f (1300)  %.3f  dlib %.1f%%\n", c, yaw,
                    pitch, eFit, eFitF, eMean, eMeanF, fit.rmsPx, fit.camera.intrinsics.fx, fit.seconds, dlibInnerPct);
        if (std::getenv("FIT_STATS")) {  // the fitted identity against the true one: how far the prior held it back
            const Eigen::Index n = std::min(fit.identity.size(), id.size());
            const Eigen::VectorXd t = id.head(n), g = fit.identity.head(n);
            std::printf("      identity |true| %.2f |fitted| %.2f, fitted along true / |true| %.2f, cosine %.2f; "
                        "prior std %.2f (landmark noise %.2f px, %.2f %% of the face width, dof %.1f)\n",
                        t.norm(), g.norm(), t.squaredNorm() > 0 ? g.dot(t) / t.squaredNorm() : 0.0,
                        t.norm() > 0 && g.norm() > 0 ? g.dot(t) / (t.norm() * g.norm()) : 0.0, fit.identitySigma,
                        fit.landmarkNoisePx, 100 * fit.landmarkNoisePx / lm.faceWidth(), fit.landmarkDof);
        }
        if (std::getenv("FIT_STATS")) {  // per-region error after the similarity alignment; its along-view (head z) part
            for (int which = 0; which < 2; ++which) {
                const Eigen::MatrixX3d& A = which == 0 ? fitted : model.rig.neutral.vertices;
                const Eigen::Matrix4d T = Eigen::umeyama(Eigen::Matrix3Xd(A.transpose()), Eigen::Matrix3Xd(truth.transpose()), true);
                for (Eigen::Index v = 0; v < A.rows(); ++v) {
                    const Eigen::Vector3d d = T.topLeftCorner<3, 3>() * A.row(v).transpose() + T.topRightCorner<3, 1>() -
                                              truth.row(v).transpose();
                    const int r = region[size_t(v)];
                    if (which == 0) {
                        regSum[size_t(r)] += mm * d.norm();
                        regDepth[size_t(r)] += mm * std::abs(d.z());
                        ++regCount[size_t(r)];
                    } else {
                        regMeanSum[size_t(r)] += mm * d.norm();
                    }
                }
            }
        }
        sumFit += eFit;
        sumMean += eMean;
        sumFitFront += eFitF;
        sumMeanFront += eMeanF;
        sumRms += fit.rmsPx;
        sumSec += fit.seconds;
        ++used;
    }
    if (used == 0) {
        std::printf("no case had dlib landmarks\n");
        return 1;
    }
    std::printf("\n%d cases (%d without dlib landmarks), contour %s, depth %s, photo terms %s, renders %s\n", used, missed,
                contour ? "on" : "off", depth ? "on" : "off", photoTerms ? "on" : "off",
                photoLook ? "photo look (varying albedo, specular, fill light, shadow, gamma, background, noise)" : "face lab");
    std::printf("mean vertex error after similarity alignment: fitted %.2f mm (front %.2f), generic neutral %.2f mm "
                "(front %.2f); ratio %.2f; target <= 2 mm\n",
                sumFit / used, sumFitFront / used, sumMean / used, sumMeanFront / used, sumFit / sumMean);
    std::printf("landmark RMS %.2f px, fit %.3f s per case\n", sumRms / used, sumSec / used);
    if (std::getenv("FIT_STATS")) {
        std::printf("per region (vertices): fitted mm (|z| part) / mean face mm\n");
        for (int r = 0; r < kRegions; ++r)
            if (regCount[size_t(r)])
                std::printf("  %-9s %6d: %5.2f (%5.2f) / %5.2f\n", regionNames[r], regCount[size_t(r)] / used,
                            regSum[size_t(r)] / regCount[size_t(r)], regDepth[size_t(r)] / regCount[size_t(r)],
                            regMeanSum[size_t(r)] / regCount[size_t(r)]);
        std::printf("dlib - true detector-vertex projection, %% of face width: mean (x, y) | RMS\n");
        for (int i = 0; i < 68; ++i)
            std::printf("  %2d: %5.1f %5.1f | %4.1f%s", i, 100 * lmSum[size_t(i)].x() / lmCount, 100 * lmSum[size_t(i)].y() / lmCount,
                        100 * std::sqrt(lmSq[size_t(i)] / lmCount), i % 4 == 3 ? "\n" : "");
    }
    return 0;
}
