// Tracker benchmark: accuracy on a rendered performance with Kinect-like noise
// (ground truth known) and per-stage speed at 640x480 with rigs of 20 and 57
// blendshapes, one thread. Not run by ctest.
//   track_bench [--frames N] [--accuracy-only] [--speed-only] [--diagnose] [--pipeline] [--seed S] [--landmarks PX] [--ict DIR]
//   track_bench --real [--seed S] [--frames N] [--write-tum DIR] [--real-rig RIGDIR] [--real-exact-only] [--identity-modes M]
//               [--identity-scale X] [--person-variation X] [--rgb-landmarks [--lm-search-px PX] [--lm-redetect N] [--lm-margin F]]
//               [--real-pipeline 20|99 [--save-rig DIR] [--rig-geometry-shapes]] [--conditioning]
//               [--shape-report [--trace SHAPE,SHAPE,... [--trace-frames A:B]]] [--try "TRACKER FLAGS"]...
//               [tracker options: --k --smoothed-weights 0|1 --joint --refine --reg --normal-radius --depth-radius --depth-gate MM --noise-weight 0|1|2 --fit-huber MM
//                --smoothness --sparsity --landmark-weight ...]
// Tracker flags include --lid-contour W (0 = off) [--lid-edges 0|1 --lid-rounds N --lid-rings R --lid-margin F --lid-step S]
// (TrackerOptions::lidContour*).
// --shape-report (--real): per-shape weight MAE and bias over the sequence beside each shape's
// observability on that frame's valid depth (its normal motion per unit weight, and the part
// of it no rigid motion or other shape explains); the MAE split into unobservable and
// observable shapes; the depth effect of the weight error; the worst frames and their shapes;
// the bias the ridge alone would give (noise free) beside the measured one, with each shape's most
// correlated partners once the rigid motion is eliminated.
// --trace: per-frame truth -> tracked of the named shapes. --try "FLAGS": one more exact-rig
// row (and exact rig + dlib with --rgb-landmarks) with these tracker flags on top, on the same
// frames, with its CPU-time ratio. FRAME_DEBUG=i (environment) writes /tmp/track_debug_i.png.
// --diagnose: per-shape conditioning against rigid motion and the other shapes,
// per-frame weight / rotation errors (fast turn marked T), per-shape errors.
// --real: an independent co-activated performance (real_performance.hpp) of a random
// ICT identity, tracked with the generic ICT rig and the person's exact rig.
// --pipeline: a rig built by buildRig from rendered captures tracks the true person.
// --real-pipeline N: the person's scan sets -> buildRig (template shapes added, expression
// prior 3, no expression refinement; --rig-expr-reg X, --rig-expr-refine 0|1, --rig-expr-view-cos C (-1: no gate), --rig-expr-fade W, --rig-expr-smooth N,
// --rig-expr-weights 0|1, --rig-neutral-refine 0|1, --rig-identity-reg X for A/B runs),
// tracked as built and cut to its captured shapes. --person-variation X: the person's
// deltas differ from the template's (real_performance.hpp expressionVariation).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <cstdlib>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Eigenvalues>

#include "real_performance.hpp"
#include "track_pipeline_case.hpp"
#include "track_sequence.hpp"
#include "wrinkle/blendshape/rig_builder.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/rig_template.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/ict_rig.hpp"
#include "wrinkle/geometry/laplacian_smoothing.hpp"
#include "wrinkle/geometry/rigid_align.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/track/fixed_lag.hpp"
#include "wrinkle/track/rgb_landmarks.hpp"
#include "wrinkle/track/tracker.hpp"

using namespace wrinkle;

namespace {

double threadCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// Pads or trims a rig to `count` shapes; extra shapes are pairwise mixes of existing ones.
Rig withShapes(const Rig& base, int count) {
    Rig r = base;
    r.deltas.resize(std::min<int>(count, base.numShapes()));
    r.names.resize(r.deltas.size());
    for (int k = 0; r.numShapes() < count; ++k) {
        const int a = k % base.numShapes(), b = (k * 7 + 3) % base.numShapes();
        r.deltas.push_back(0.5 * (base.deltas[a] + base.deltas[b]));
        r.names.push_back(base.names[a] + "+" + base.names[b]);
    }
    return r;
}

bool gNoise = true;
TrackerOptions gOpt;
double gFastTurn = 30;
unsigned gSeed = 7;
double gLandmarkNoise = -1;  // >= 0: frames carry 2D landmarks with this pixel noise

int gLagFrames = 0;     // --lag L: extra rows with the tracker's output through a FixedLagSmoother, lag L
double gLagSigma = FixedLagOptions().weightSigma;  // --lag-sigma S: its weightSigma (0 = a box)

// lag > 0: the results through a FixedLagSmoother(lag, gLagSigma), each frame scored with the
// result published for it.
void accuracy(const Rig& rig, const std::string& label, int frames, const TrackerOptions& opt, int lag = 0) {
    test::PerformanceOptions po;
    po.frames = frames;
    po.noise = gNoise;
    po.fastTurnDeg = gFastTurn;
    po.seed = gSeed;
    po.landmarkNoisePx = gLandmarkNoise;
    test::Performance perf(rig, po);
    Tracker tracker(rig, opt);
    test::TrackScore score;
    TrackTimings sum;
    int initFrames = 0;
    FixedLagOptions fo;
    fo.lagFrames = lag;
    fo.weightSigma = gLagSigma;
    FixedLagSmoother smoother(fo, &rig);
    std::vector<TrackResult> results;
    for (int i = 0; i < perf.size(); ++i) {
        TrackResult out;
        if (smoother.push(tracker.track(perf.frame(i)), out)) results.push_back(std::move(out));
    }
    for (TrackResult out; smoother.flush(out);) results.push_back(std::move(out));
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult& r = results[static_cast<size_t>(i)];
        if (r.status & kTrackInitialized) ++initFrames;
        // Frames in the temporal window of the initialization are scored too (no warm-up excluded).
        score.add(perf, i, r, true);
        sum.total += r.timings.total;
        if (r.status != kTrackOk && r.status != kTrackInitialized)
            std::printf("  frame %d: %s, %d icp inliers\n", i, r.report().c_str(), r.icp.correspondences);
    }
    score.finish();
    std::printf("accuracy %-28s %d frames (%d shapes, %d moving): weight MAE %.4f, vertex %.3f mm, pose %.3f mm / %.3f deg "
                "(raw %.3f mm / %.3f deg; max %.2f mm / %.2f deg), flagged %d, inits %d, %.2f ms/frame (%s build)\n",
                (lag > 0 ? label + ", fixed lag " + std::to_string(lag) : label).c_str(), score.frames, rig.numShapes(),
                static_cast<int>(perf.activeShapes().size()),
                score.weightMae, score.vertexMm, score.translationMm, score.rotationDeg, score.rawTranslationMm,
                score.rawRotationDeg, score.maxTranslationMm, score.maxRotationDeg, score.flagged, initFrames,
                sum.total / score.frames,
#ifdef NDEBUG
                "optimized"
#else
                "debug"
#endif
    );
}

void speed(const Rig& rig, const std::string& label, int frames) {
    test::PerformanceOptions po;
    po.frames = frames;
    po.landmarkNoisePx = gLandmarkNoise;  // --landmarks PX: frames carry 68 landmarks (the landmark term's cost)
    test::Performance perf(rig, po);
    std::vector<Frame> fs;
    for (int i = 0; i < frames; ++i) fs.push_back(perf.frame(i));
    Tracker tracker(rig, gOpt);
    TrackTimings sum;
    int n = 0;
    double cpu = 0;
    std::vector<double> totals;  // per-frame wall, ms (for the median)
    for (int rep = 0; rep < 3; ++rep) {
        tracker.reset();
        for (int i = 0; i < frames; ++i) {
            const double c0 = threadCpuMs();
            const TrackResult r = tracker.track(fs[i]);
            const double c1 = threadCpuMs();
            if (i < 5 || !r.tracked) continue;  // skip the initialization and the smoothing warm-up
            sum.smoothing += r.timings.smoothing;
            sum.icp += r.timings.icp;
            sum.correspondences += r.timings.correspondences;
            sum.nnls += r.timings.nnls;
            sum.reconstruction += r.timings.reconstruction;
            sum.total += r.timings.total;
            totals.push_back(r.timings.total);
            cpu += c1 - c0;
            ++n;
        }
    }
    const double k = 1.0 / std::max(1, n);
    std::sort(totals.begin(), totals.end());
    const double median = totals.empty() ? 0.0 : totals[totals.size() / 2];
    std::printf("speed %-30s %2d shapes, %5d vertices, 640x480: smoothing %.3f, icp %.3f, correspondences %.3f, "
                "nnls %.3f, reconstruction %.3f, total %.3f ms/frame wall = %.0f fps (median %.3f ms); thread CPU %.3f "
                "ms/frame = %.0f fps (%d frames)\n",
                label.c_str(), rig.numShapes(), rig.numVertices(), sum.smoothing * k, sum.icp * k,
                sum.correspondences * k, sum.nnls * k, sum.reconstruction * k, sum.total * k, 1000.0 / (sum.total * k),
                median, cpu * k, 1000.0 / (cpu * k), n);
}


// Diagnostics (--diagnose): how well depth separates the rig's shapes from each other
// and from rigid head motion, and where the tracker's errors come from.
void conditioning(const Rig& rig, const std::string& label) {
    // Point-to-plane Jacobian rows of front-facing vertices (normal z > 0.3), mm:
    // 6 rigid columns (rotation about the head origin, translation), then the shapes.
    const double mm = millimetresPerUnit(rig.neutral.units);
    const Eigen::MatrixX3d N = rig.neutral.hasNormals() ? rig.neutral.normals
                                                        : computeVertexNormals(rig.neutral.vertices, rig.neutral.triangles);
    const int n = rig.numShapes();
    std::vector<int> vis;
    for (int v = 0; v < rig.numVertices(); v += 3)
        if (N(v, 2) > 0.3) vis.push_back(v);
    Eigen::MatrixXd J(vis.size(), 6 + n);
    for (size_t r = 0; r < vis.size(); ++r) {
        const int v = vis[r];
        const Eigen::Vector3d x = mm * rig.neutral.vertices.row(v).transpose(), nv = N.row(v).transpose();
        J.block<1, 3>(r, 0) = (x.cross(nv) * (M_PI / 180)).transpose();  // mm per degree
        J.block<1, 3>(r, 3) = nv.transpose();                             // mm per mm
        for (int i = 0; i < n; ++i) J(r, 6 + i) = mm * nv.dot(rig.deltas[i].row(v).transpose());
    }
    // Each shape column: how much of it a rigid motion or the other shapes explain.
    Eigen::MatrixXd Jn = J;
    for (int c = 0; c < J.cols(); ++c) Jn.col(c) /= std::max(1e-12, J.col(c).norm());
    std::printf("conditioning %s: %zu front vertices\n", label.c_str(), vis.size());
    const Eigen::MatrixXd Rg = Jn.leftCols(6);
    for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd b = Jn.col(6 + i);
        const Eigen::VectorXd pr = Rg * Rg.colPivHouseholderQr().solve(b);
        Eigen::MatrixXd others(J.rows(), 5 + n);
        others << Rg, Jn.middleCols(6, i), Jn.rightCols(n - 1 - i);
        const Eigen::VectorXd po = others * others.colPivHouseholderQr().solve(b);
        int best = -1;
        double bc = 0;
        for (int k = 0; k < n; ++k)
            if (k != i && std::abs(b.dot(Jn.col(6 + k))) > std::abs(bc)) bc = b.dot(Jn.col(6 + k)), best = k;
        std::printf("  %-22s rms %.2f mm/unit; explained by rigid %.3f, by rigid+others %.3f; most similar %s (cos %+.3f)\n",
                    rig.names[i].c_str(), J.col(6 + i).norm() / std::sqrt(double(J.rows())), pr.norm(), po.norm(),
                    best >= 0 ? rig.names[best].c_str() : "-", bc);
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Jn.transpose() * Jn);
    std::printf("  eigenvalues of the normalized [rigid | shapes] Gram (smallest 6): ");
    for (int k = 0; k < std::min<int>(6, es.eigenvalues().size()); ++k) std::printf("%.4f ", es.eigenvalues()[k]);
    std::printf("\n");
}

void diagnose(const Rig& rig, const std::string& label, int frames, const TrackerOptions& opt) {
    conditioning(rig, label);
    test::PerformanceOptions po;
    po.frames = frames;
    po.noise = gNoise;
    po.fastTurnDeg = gFastTurn;
    po.seed = gSeed;
    test::Performance perf(rig, po);
    Tracker tracker(rig, opt);
    const int n = rig.numShapes();
    Eigen::VectorXd shapeAbs = Eigen::VectorXd::Zero(n), shapeSigned = Eigen::VectorXd::Zero(n);
    const double T = frames / po.fps, t0 = 0.5 * T - po.fastTurnSeconds, t1 = t0 + 2 * po.fastTurnSeconds;
    double rotTurn = 0, rotRest = 0, rawTurn = 0, rawRest = 0, wTurn = 0, wRest = 0;
    int nTurn = 0, nRest = 0;
    Eigen::Vector3d axisErr = Eigen::Vector3d::Zero();  // mean signed rotation error in the head frame (deg)
    std::printf("diagnose %s: active shapes:", label.c_str());
    for (int a : perf.activeShapes()) std::printf(" %s", rig.names[a].c_str());
    std::printf("\n  frame  t      wMAE   rot(deg) raw(deg) trans(mm) err axis (head frame, deg)\n");
    for (int i = 0; i < perf.size(); ++i) {
        const TrackResult r = tracker.track(perf.frame(i));
        const Eigen::VectorXd e = r.weights - perf.weights(i);
        shapeAbs += e.cwiseAbs();
        shapeSigned += e;
        const Pose gt = perf.pose(i);
        const Eigen::AngleAxisd ea(gt.linear().transpose() * r.pose.linear());
        const Eigen::Vector3d ev = ea.axis() * ea.angle() * 180 / M_PI;
        axisErr += ev;
        const double rd = ea.angle() * 180 / M_PI;
        const double raw = Eigen::AngleAxisd(r.rawPose.linear() * gt.linear().transpose()).angle() * 180 / M_PI;
        const double t = i / po.fps;
        const bool turn = t > t0 && t < t1;
        (turn ? rotTurn : rotRest) += rd;
        (turn ? rawTurn : rawRest) += raw;
        (turn ? wTurn : wRest) += e.cwiseAbs().mean();
        ++(turn ? nTurn : nRest);
        if (i % 10 == 0 || (turn && i % 2 == 0))
            std::printf("  %4d %6.2f %s %.4f %7.3f %7.3f %7.3f   %+.2f %+.2f %+.2f\n", i, t, turn ? "T" : " ",
                        e.cwiseAbs().mean(), rd, raw, (r.pose.translation() - gt.translation()).norm() * 1000, ev.x(),
                        ev.y(), ev.z());
    }
    std::printf("  rotation: fast turn %.3f deg (raw %.3f) over %d frames, rest %.3f deg (raw %.3f); weight MAE turn %.4f, "
                "rest %.4f; mean signed rotation error (head axes) %+.3f %+.3f %+.3f deg\n",
                rotTurn / std::max(1, nTurn), rawTurn / std::max(1, nTurn), nTurn, rotRest / std::max(1, nRest),
                rawRest / std::max(1, nRest), wTurn / std::max(1, nTurn), wRest / std::max(1, nRest),
                axisErr.x() / frames, axisErr.y() / frames, axisErr.z() / frames);
    std::printf("  per-shape weight error (mean |e|, mean e):\n");
    for (int k = 0; k < n; ++k)
        if (shapeAbs[k] / frames > 0.01)
            std::printf("    %-22s %.4f %+.4f%s\n", rig.names[k].c_str(), shapeAbs[k] / frames, shapeSigned[k] / frames,
                        std::find(perf.activeShapes().begin(), perf.activeShapes().end(), k) != perf.activeShapes().end()
                            ? " (active)"
                            : "");
}


// --real: the independent co-activated performance (real_performance.hpp) tracked
// with the generic ICT rig, the person's exact rig (default options and
// --sparsity 0), and a still face (true neutral at the true pose) as a floor.
struct RealScore {
    double weightMae = 0, vertexMm = 0, worstMm = 0, rotationDeg = 0, centreMm = 0, msPerFrame = 0;
    double mouthOpenMm = 0, restMm = 0;
    int frames = 0, flagged = 0, mouthOpenFrames = 0;
    Eigen::VectorXd shapeMae, shapeBias;  // per person shape: mean |error|, mean signed error
    std::vector<double> frameMm;           // per frame: mean vertex error, mm
    std::vector<Eigen::VectorXd> estimate; // per frame: tracked weights mapped to the person's shapes
    double cpuMs = 0;                      // tracker thread CPU time per frame
    double rounds = 0;                     // weight-fit rounds per frame
    double solves = 0;                     // NNLS free-set solves per frame
    TrackTimings stage;                    // per frame, wall ms per stage (TrackResult::timings)
};

bool gConditioning = false, gLandmarkBiasSet = false;
bool gReal = false, gRealOnlyExact = false, gRgbLandmarks = false, gShapeReport = false;
RgbLandmarkOptions gLandmarkOpt;  // --rgb-landmarks: the landmarker (--lm-search-px, --lm-redetect, --lm-margin)
std::string gWriteTum, gRealRig, gSaveRig;
std::vector<std::string> gTry;
std::vector<std::string> gTrace;
int gTraceFrom = 0, gTraceTo = 1 << 30;  // --trace-frames A:B  // --trace A,B,...: per-frame truth -> tracked of these shapes (exact-rig rows)  // --try "FLAGS": extra exact-rig rows with these tracker flags on top
int gRealModes = 5;
int gRealPipeline = 0;  // > 0: build the person's rig from this many expression scan sets (0 = off; 99 = every driven shape)
double gIdentityScale = 3.0;
double gExpressionVariation = 0.0;
bool gRigGeometryShapes = false;  // --rig-geometry-shapes: the built rig's delta error per captured shape
RigBuildOptions gBuild;  // --rig-* flags: the pipeline's build options (A/B runs)  // --person-variation X: the person's deltas differ from the template's

// Tracker options from the command line (also the rows of --try "FLAGS"): true when
// argv[i] was one (i then points at its last argument).
bool trackerFlag(int argc, char** argv, int& i, TrackerOptions& t) {
    const std::string f = argv[i];
    if (f == "--no-filter") return t.poseFilter.enabled = false, true;
    if (f == "--one-euro") return t.poseFilter.kind = PoseFilterOptions::Kind::OneEuro, true;
    if (i + 1 >= argc) return false;
    const char* v = argv[i + 1];
    const double x = std::atof(v);
    const int k = std::atoi(v);
    if (f == "--k") t.smoothing.frames = k;
    else if (f == "--smoothed-weights") t.smoothedDepthForWeights = k != 0;
    else if (f == "--refine") t.poseRefinements = k;
    else if (f == "--oe-min") t.poseFilter.translationMinCutoff = t.poseFilter.rotationMinCutoff = x;
    else if (f == "--oe-beta-r") t.poseFilter.rotationBeta = x;
    else if (f == "--oe-beta-t") t.poseFilter.translationBeta = x;
    else if (f == "--level-gain") t.poseFilter.levelGain = x;
    else if (f == "--trend-gain") t.poseFilter.trendGain = x;
    else if (f == "--decay") t.smoothing.decay = x;
    else if (f == "--gate") t.smoothing.maxDeviation = x;
    else if (f == "--reg") t.regularization = x;
    else if (f == "--depth-radius") t.fitDepthRadiusPx = k;
    else if (f == "--depth-gate") t.fitDepthGateMm = x;
    else if (f == "--normal-radius") t.fitNormalRadiusPx = k;
    else if (f == "--noise-weight") t.fitNoiseWeighting = k;
    else if (f == "--fit-huber") t.fitHuberMm = x;
    else if (f == "--fit-iterations") t.fitIterations = k;
    else if (f == "--joint") t.jointIterations = k;
    else if (f == "--rigid-samples") t.rigidSamples = k;
    else if (f == "--sparsity") t.sparsity = x;
    else if (f == "--reweight") t.sparsityReweight = x;
    else if (f == "--landmark-weight") t.landmarkWeight = x;
    else if (f == "--smoothness") t.smoothness = x;
    else if (f == "--landmark-bias") t.landmarkBiasFrames = k, gLandmarkBiasSet = true;
    else if (f == "--landmark-huber") t.landmarkHuberPx = x;
    else if (f == "--sparsity-cap") t.sparsityCap = x;
    else if (f == "--samples") t.samples = k;
    else if (f == "--icp-iters") {  // per level, finest first: "A,B,C"
        t.icp.iterations.clear();
        std::stringstream ss(v);
        for (std::string w; std::getline(ss, w, ',');) t.icp.iterations.push_back(std::atoi(w.c_str()));
    } else if (f == "--icp-levels") t.icp.levels = k;
    else if (f == "--sample-normal-z") t.sampleMinNormalZ = x;
    else if (f == "--outlier") t.outlierSigmas = x;
    else if (f == "--max-corr") t.maxCorrespondenceDistance = x;
    else if (f == "--upper") t.upperBound = x;
    else if (f == "--hole-edge") t.holeEdgeWeight = x;
    else if (f == "--hole-edge-ratio") t.holeEdgeOpenRatio = x;
    else if (f == "--hole-edge-gap") t.holeEdgeGapPx = k;
    else if (f == "--hole-edge-max") t.holeEdgeMaxPx = k;
    else if (f == "--hole-edge-min") t.holeEdgeMinPx = k;
    else if (f == "--hole-edge-turn") t.holeEdgeMaxTurnDeg = x;
    else if (f == "--lid-contour") t.lidContourWeight = x;
    else if (f == "--lid-rings") t.lidContourRings = k;
    else if (f == "--lid-margin") t.lidContourMarginFrac = x;
    else if (f == "--lid-step") t.lidContourColumnStep = k;
    else if (f == "--lid-rounds") t.lidContourRounds = k;
    else if (f == "--lid-edges") t.lidContourEdges = k != 0;
    else return false;
    ++i;
    return true;
}

// --try "FLAGS": the tracker options `base` changed by FLAGS (whitespace-separated).
TrackerOptions withFlags(const TrackerOptions& base, const std::string& flags) {
    TrackerOptions t = base;
    std::vector<std::string> words;
    std::istringstream is(flags);
    for (std::string w; is >> w;) words.push_back(w);
    std::vector<char*> av;
    for (auto& w : words) av.push_back(w.data());
    for (int i = 0; i < static_cast<int>(av.size()); ++i)
        if (!trackerFlag(static_cast<int>(av.size()), av.data(), i, t))
            std::fprintf(stderr, "track_bench: --try: unknown tracker flag %s\n", av[i]), std::exit(2);
    return t;
}

// FRAME_DEBUG=i (environment): /tmp/track_debug_<i>.png, the frame's depth (grey, holes black) with the
// tracked mesh's camera-facing vertices: green = depth within 1 cm, blue = depth farther, red = hole;
// yellow = the true lip landmarks, magenta = the tracked ones.
void debugFrame(const bench::RealPerformance& perf, const Frame& fr, const Eigen::MatrixX3d& E, const Pose& pose, double s, int i) {
    const Intrinsics& K = fr.intrinsics;
    cv::Mat img(K.height, K.width, CV_8UC3, cv::Scalar(0, 0, 0));
    for (int y = 0; y < K.height; ++y)
        for (int x = 0; x < K.width; ++x) {
            const float d = fr.depth.at<float>(y, x);
            if (d > 0) img.at<cv::Vec3b>(y, x) = cv::Vec3b::all(static_cast<uchar>(std::clamp(255 - (d - 0.6) * 1500, 40.0, 255.0)));
        }
    Eigen::MatrixX3d P(E.rows(), 3);
    for (int v = 0; v < E.rows(); ++v) P.row(v) = (pose * (s * E.row(v).transpose())).transpose();
    const Eigen::MatrixX3d N = computeVertexNormals(P, perf.person().neutral.triangles);
    for (int v = 0; v < P.rows(); ++v) {
        const Eigen::Vector3d p = P.row(v).transpose();
        Eigen::Vector3d nv = N.row(v).transpose();
        if (nv.dot(p) > 0) nv = -nv;
        if (nv.dot(-p.normalized()) < 0.3) continue;
        const Eigen::Vector2d uv = K.project(p);
        const int u = static_cast<int>(std::lround(uv.x())), w = static_cast<int>(std::lround(uv.y()));
        if (u < 0 || w < 0 || u >= K.width || w >= K.height) continue;
        const float d = fr.depth.at<float>(w, u);
        const cv::Vec3b c = !(d > 0) ? cv::Vec3b(0, 0, 255) : std::abs(d - p.z()) < 0.01 ? cv::Vec3b(0, 200, 0) : cv::Vec3b(255, 80, 0);
        img.at<cv::Vec3b>(w, u) = c;
    }
    const Eigen::MatrixX3d T = perf.cameraVertices(i);
    for (int l = 48; l < 68; ++l) {
        const int v = perf.person().landmarkVertices[l];
        const Eigen::Vector2d a = K.project(T.row(v).transpose()), b = K.project(P.row(v).transpose());
        cv::drawMarker(img, cv::Point(std::lround(a.x()), std::lround(a.y())), cv::Scalar(0, 255, 255), cv::MARKER_CROSS, 5);
        cv::drawMarker(img, cv::Point(std::lround(b.x()), std::lround(b.y())), cv::Scalar(255, 0, 255), cv::MARKER_TILTED_CROSS, 5);
    }
    const std::string path = "/tmp/track_debug_" + std::to_string(i) + ".png";
    cv::Mat big;
    cv::resize(img(cv::Rect(200, 120, 240, 260)), big, cv::Size(), 3, 3, cv::INTER_NEAREST);
    cv::imwrite(path, big);
    std::printf("  wrote %s\n", path.c_str());
}

// lag > 0: the tracker's results through a FixedLagSmoother(lag); frame i is scored with the
// result published for it (lag frames later), the smoother's CPU time counted with the tracker's.
RealScore trackReal(const bench::RealPerformance& perf, const Rig& rig, const TrackerOptions& opt, bool still,
                    const std::vector<Frame>& frames, int lag = 0) {
    const Rig& person = perf.person();
    std::vector<int> map(rig.numShapes());
    for (int i = 0; i < rig.numShapes(); ++i) map[i] = person.find(rig.names[i]);
    TrackerOptions to = opt;
    if (lag > 0) to.reconstruct = false;  // the smoother rebuilds the vertices from its weights
    Tracker tracker(rig, to);
    const double s = tracker.metresPerUnit();
    RealScore sc;
    sc.shapeMae = Eigen::VectorXd::Zero(person.numShapes());
    sc.shapeBias = sc.shapeMae;
    const int jaw = person.find("jawOpen");
    std::vector<TrackResult> results;  // per frame, as published
    std::vector<double> cpu;           // per frame: the tracker's (and smoother's) thread CPU, ms
    if (!still) {
        FixedLagOptions fo;
        fo.lagFrames = lag;
        fo.weightSigma = gLagSigma;
        FixedLagSmoother smoother(fo, &rig);
        TrackResult out;
        for (int i = 0; i < perf.size(); ++i) {
            const double c0 = threadCpuMs();
            TrackResult r = tracker.track(frames[i]);
            const bool got = smoother.push(std::move(r), out);
            cpu.push_back(threadCpuMs() - c0);
            if (got) results.push_back(out);
        }
        while (smoother.flush(out)) results.push_back(out);
    }
    for (int i = 0; i < perf.size(); ++i) {
        TrackResult r;
        Eigen::VectorXd w = Eigen::VectorXd::Zero(person.numShapes());
        Eigen::MatrixX3d Ee;
        Pose pose;
        if (still) {
            Ee = person.neutral.vertices;
            pose = perf.pose(i);
        } else {
            r = results[i];
            sc.cpuMs += cpu[i];
            sc.rounds += r.fitRounds;
            sc.solves += r.nnlsSolves;
            sc.flagged += r.tracked ? 0 : 1;
            sc.msPerFrame += r.timings.total;
            sc.stage.smoothing += r.timings.smoothing, sc.stage.icp += r.timings.icp;
            sc.stage.correspondences += r.timings.correspondences, sc.stage.nnls += r.timings.nnls;
            sc.stage.reconstruction += r.timings.reconstruction, sc.stage.total += r.timings.total;
            for (int k = 0; k < rig.numShapes(); ++k)
                if (map[k] >= 0) w[map[k]] = r.weights[k];
            Ee = r.vertices;
            pose = r.pose;
        }
        if (!still && std::getenv("FRAME_DEBUG") && std::atoi(std::getenv("FRAME_DEBUG")) == i) debugFrame(perf, frames[i], Ee, pose, s, i);
        const Eigen::VectorXd e = (w - perf.weights(i)).cwiseAbs();
        sc.weightMae += e.mean();
        sc.shapeMae += e;
        sc.shapeBias += w - perf.weights(i);
        sc.estimate.push_back(w);
        const Eigen::MatrixX3d Pt = perf.cameraVertices(i);
        double sum = 0;
        Eigen::Vector3d ce = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
        for (int v = 0; v < Pt.rows(); ++v) {
            const Eigen::Vector3d pe = pose * (s * Ee.row(v).transpose());
            sum += (pe - Pt.row(v).transpose()).norm();
            ce += pe, ct += Pt.row(v).transpose();
        }
        const double mm = 1000 * sum / Pt.rows();
        sc.vertexMm += mm;
        sc.worstMm = std::max(sc.worstMm, mm);
        sc.frameMm.push_back(mm);
        sc.centreMm += 1000 * (ce - ct).norm() / Pt.rows();
        sc.rotationDeg += Eigen::AngleAxisd(pose.linear() * perf.pose(i).linear().transpose()).angle() * 180 / M_PI;
        if (jaw >= 0 && perf.weights(i)[jaw] > 0.4) sc.mouthOpenMm += mm, ++sc.mouthOpenFrames;
        else sc.restMm += mm;
        ++sc.frames;
    }
    const double k = 1.0 / std::max(1, sc.frames);
    sc.weightMae *= k, sc.vertexMm *= k, sc.centreMm *= k, sc.rotationDeg *= k, sc.msPerFrame *= k, sc.cpuMs *= k, sc.rounds *= k, sc.solves *= k;
    sc.shapeMae *= k;
    sc.shapeBias *= k;
    for (double* t : {&sc.stage.smoothing, &sc.stage.icp, &sc.stage.correspondences, &sc.stage.nnls,
                      &sc.stage.reconstruction, &sc.stage.total})
        *t *= k;
    sc.mouthOpenMm /= std::max(1, sc.mouthOpenFrames);
    sc.restMm /= std::max(1, sc.frames - sc.mouthOpenFrames);
    return sc;
}

void printReal(const char* label, const RealScore& s) {
    std::printf("real %-34s weight MAE %.3f, vertex %.2f mm (worst frame %.2f; mouth open %.2f over %d frames, rest "
                "%.2f), rotation %.2f deg, face centre %.2f mm, flagged %d, %.2f ms/frame (thread CPU %.2f)\n",
                label, s.weightMae, s.vertexMm, s.worstMm, s.mouthOpenMm, s.mouthOpenFrames, s.restMm, s.rotationDeg,
                s.centreMm, s.flagged, s.msPerFrame, s.cpuMs);
    if (s.cpuMs > 0)
        std::printf("     stages (wall ms/frame): smoothing %.2f, icp %.2f, correspondences %.2f, nnls %.2f (%.1f solves in %.1f "
                    "rounds), reconstruction %.2f\n",
                    s.stage.smoothing, s.stage.icp, s.stage.correspondences, s.stage.nnls, s.solves, s.rounds,
                    s.stage.reconstruction);
}

void printShapes(const Rig& person, const RealScore& s) {
    std::printf("     per-shape weight MAE:");
    for (const char* n : {"jawOpen", "mouthLowerDown_L", "mouthLowerDown_R", "mouthFunnel", "mouthClose", "eyeWide_L",
                          "eyeWide_R", "eyeBlink_L", "eyeBlink_R", "eyeSquint_L", "browInnerUp_L", "browOuterUp_L",
                          "mouthSmile_L", "cheekSquint_L"}) {
        const int k = person.find(n);
        if (k >= 0) std::printf(" %s %.3f (%+.3f)", n, s.shapeMae[k], s.shapeBias[k]);
    }
    std::vector<int> order(person.numShapes());
    for (int k = 0; k < person.numShapes(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return s.shapeMae[a] > s.shapeMae[b]; });
    std::printf("\n     largest:");
    for (int j = 0; j < 10 && j < person.numShapes(); ++j)
        std::printf(" %s %.3f (%+.3f)", person.names[order[j]].c_str(), s.shapeMae[order[j]], s.shapeBias[order[j]]);
    std::printf("\n");
}

// --shape-report: how well the frame's depth sees each of the person's shapes. Per
// frame, the visible vertices (their pixel has depth within 5 mm of the true surface:
// eye and mouth holes, grazing-angle holes and projector shadows excluded; every 3rd
// vertex) give point-to-plane rows (camera-frame normal . displacement, mm) for the 6
// rigid motions and the shapes; their Gram matrix M_f is kept per frame.
struct Observability {
    std::vector<Eigen::MatrixXd> gram;  // per frame, (6 + n)^2, mm^2 per vertex (divided by the visible count)
    std::vector<int> visible;           // per frame, visible vertices used
    Eigen::VectorXd rmsMm, independentMm;  // per shape, mean over frames: rms normal motion per unit weight, and
                                           // the part of it no rigid motion or other shapes explain (Schur complement)
};

Observability shapeObservability(const bench::RealPerformance& perf, const std::vector<Frame>& frames) {
    const Rig& person = perf.person();
    const int n = person.numShapes(), D = 6 + n;
    const double s = perf.metresPerUnit();
    const Intrinsics& K = frames[0].intrinsics;
    Observability ob;
    ob.rmsMm = ob.independentMm = Eigen::VectorXd::Zero(n);
    for (int f = 0; f < perf.size(); ++f) {
        const Eigen::MatrixX3d P = perf.cameraVertices(f);
        const Eigen::MatrixX3d N = computeVertexNormals(P, person.neutral.triangles);
        const Eigen::Matrix3d R = perf.pose(f).linear();
        const Eigen::Vector3d c = P.colwise().mean().transpose();
        Eigen::MatrixXd M = Eigen::MatrixXd::Zero(D, D);
        Eigen::VectorXd row(D);
        int cnt = 0;
        for (int v = 0; v < P.rows(); v += 3) {
            const Eigen::Vector3d p = P.row(v).transpose();
            Eigen::Vector3d nv = N.row(v).transpose();
            if (nv.dot(p) > 0) nv = -nv;  // toward the camera
            if (nv.dot(-p.normalized()) < 0.2) continue;
            const Eigen::Vector2d uv = K.project(p);
            const int u = static_cast<int>(std::lround(uv.x())), w = static_cast<int>(std::lround(uv.y()));
            if (u < 0 || w < 0 || u >= K.width || w >= K.height) continue;
            const float d = frames[f].depth.at<float>(w, u);
            if (!(d > 0) || std::abs(d - p.z()) > 0.005) continue;
            row.head<3>() = 1000 * (p - c).cross(nv);  // mm per radian about the face centre
            row.segment<3>(3) = 1000 * nv;              // mm per metre
            for (int i = 0; i < n; ++i) row[6 + i] = 1000 * s * nv.dot(R * person.deltas[i].row(v).transpose());
            M.selfadjointView<Eigen::Lower>().rankUpdate(row);
            ++cnt;
        }
        M = M.selfadjointView<Eigen::Lower>();
        M /= std::max(1, cnt);
        ob.gram.push_back(M);
        ob.visible.push_back(cnt);
        // Independent part of shape i: 1 / (M^-1)_ii (a tiny ridge keeps zero shapes finite).
        Eigen::MatrixXd Mr = M;
        Mr.diagonal().array() += 1e-9 + 1e-9 * M.diagonal().maxCoeff();
        const Eigen::MatrixXd Mi = Mr.ldlt().solve(Eigen::MatrixXd::Identity(D, D));
        for (int i = 0; i < n; ++i) {
            ob.rmsMm[i] += std::sqrt(std::max(0.0, M(6 + i, 6 + i)));
            ob.independentMm[i] += std::sqrt(std::max(0.0, 1.0 / Mi(6 + i, 6 + i) - 1e-9));
        }
    }
    ob.rmsMm /= perf.size();
    ob.independentMm /= perf.size();
    return ob;
}

// The depth effect of a weight error e at frame f: the rms (mm, over the visible
// vertices) of the point-to-plane motion of e after the best rigid correction.
double depthEffectMm(const Observability& ob, int f, const Eigen::VectorXd& e) {
    const Eigen::MatrixXd& M = ob.gram[f];
    const int n = static_cast<int>(e.size());
    Eigen::Matrix<double, 6, 6> Mpp = M.topLeftCorner<6, 6>();
    Mpp.diagonal().array() += 1e-12;
    const Eigen::Matrix<double, 6, 1> g = M.topRightCorner(6, n) * e;
    const double q = e.dot(M.bottomRightCorner(n, n) * e) - g.dot(Mpp.ldlt().solve(g));
    return std::sqrt(std::max(0.0, q));
}

constexpr double kUnobservableMm = 0.05;  // independent normal motion per unit weight below this: depth cannot see it

void printShapeReport(const bench::RealPerformance& perf, const Observability& ob, const RealScore& sc, bool full = true) {
    const Rig& person = perf.person();
    const int n = person.numShapes(), F = perf.size();
    Eigen::VectorXd meanTrue = Eigen::VectorXd::Zero(n), maxTrue = meanTrue;
    for (int f = 0; f < F; ++f) meanTrue += perf.weights(f) / F, maxTrue = maxTrue.cwiseMax(perf.weights(f));
    std::vector<int> order(n);
    for (int k = 0; k < n; ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return sc.shapeMae[a] > sc.shapeMae[b]; });
    double visible = 0;
    for (int c : ob.visible) visible += c;
    if (full)
        std::printf("  shape report: weight MAE = mean over all %d frames and all %d shapes of the person's rig (%d driven "
                "above 0.01; undriven shapes count with truth 0); observability from the true mesh on each frame's "
                "valid depth (%.0f visible vertices of every 3rd on average)\n",
                F, n, perf.drivenShapes(), visible / F);
    if (full)
        std::printf("    %-18s %6s %5s %6s %7s %8s %8s %s\n", "shape", "truth", "max", "MAE", "bias", "rms", "indep",
                    "(mm per unit weight: normal motion, the part no rigid motion or other shape explains)");
    double unobsMae = 0, obsMae = 0;
    int unobsN = 0;
    for (int k : order) {
        const bool unobs = ob.independentMm[k] < kUnobservableMm;
        (unobs ? unobsMae : obsMae) += sc.shapeMae[k];
        unobsN += unobs;
        if (full)
            std::printf("    %-18s %6.3f %5.2f %6.3f %+7.3f %8.3f %8.3f%s\n", person.names[k].c_str(), meanTrue[k], maxTrue[k],
                    sc.shapeMae[k], sc.shapeBias[k], ob.rmsMm[k], ob.independentMm[k], unobs ? "  unobservable" : "");
    }
    std::printf("    weight MAE %.4f = %.4f from %d unobservable shapes (independent motion < %.2f mm per unit) + %.4f from "
                "the other %d; MAE over the observable shapes alone %.4f\n",
                sc.weightMae, unobsMae / n, unobsN, kUnobservableMm, obsMae / n, n - unobsN,
                obsMae / std::max(1, n - unobsN));
    if (!gTrace.empty()) {
        std::printf("    trace: frame, vertex error mm, depth effect mm, then truth -> tracked of");
        for (const auto& nm : gTrace) std::printf(" %s", nm.c_str());
        std::printf("\n");
        for (int f = std::max(0, gTraceFrom); f < std::min(F, gTraceTo + 1); ++f) {
            std::printf("      %3d %5.2f %5.2f", f, sc.frameMm[f], depthEffectMm(ob, f, sc.estimate[f] - perf.weights(f)));
            for (const auto& nm : gTrace) {
                const int k = person.find(nm);
                if (k >= 0) std::printf("  %.2f->%.2f", perf.weights(f)[k], sc.estimate[f][k]);
            }
            std::printf("\n");
        }
    }
    if (!full) return;
    // Per frame: the depth effect of the weight error (true pose), and the worst frames.
    std::vector<double> wmae(F), eff(F);
    double effSum = 0;
    for (int f = 0; f < F; ++f) {
        const Eigen::VectorXd e = sc.estimate[f] - perf.weights(f);
        wmae[f] = e.cwiseAbs().mean();
        eff[f] = depthEffectMm(ob, f, e);
        effSum += eff[f];
    }
    std::printf("    depth effect of the weight error (rms point-to-plane motion on the visible vertices after the best "
                "rigid correction): mean %.3f mm per frame\n",
                effSum / F);
    std::vector<int> fo(F);
    for (int f = 0; f < F; ++f) fo[f] = f;
    std::sort(fo.begin(), fo.end(), [&](int a, int b) { return sc.frameMm[a] > sc.frameMm[b]; });
    std::printf("    worst frames by vertex error (mm; weight MAE; depth effect mm; largest errors: shape truth -> tracked):\n");
    for (int j = 0; j < std::min(8, F); ++j) {
        const int f = fo[j];
        const Eigen::VectorXd e = sc.estimate[f] - perf.weights(f);
        std::vector<int> so(n);
        for (int k = 0; k < n; ++k) so[k] = k;
        std::partial_sort(so.begin(), so.begin() + 4, so.end(), [&](int a, int b) { return std::abs(e[a]) > std::abs(e[b]); });
        std::printf("      frame %3d: %.2f mm; %.3f; %.3f;", f, sc.frameMm[f], wmae[f], eff[f]);
        for (int q = 0; q < 4; ++q)
            std::printf(" %s %.2f -> %.2f", person.names[so[q]].c_str(), perf.weights(f)[so[q]], sc.estimate[f][so[q]]);
        std::printf("\n");
    }
    // What the ridge alone does: per frame, the noise-free unbounded estimate
    // (S + lambda_r I)^-1 S alpha with S the shapes' Gram after eliminating the rigid
    // motion (true pose, true visible depth); its mean bias per shape beside the
    // measured one, and each shape's most correlated partners in S (mean over frames).
    const double lam = gOpt.regularization;
    Eigen::VectorXd ridgeBias = Eigen::VectorXd::Zero(n);
    Eigen::MatrixXd corr = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd schurDiag = Eigen::VectorXd::Zero(n);
    for (int f = 0; f < F; ++f) {
        const Eigen::MatrixXd& M = ob.gram[f];
        Eigen::Matrix<double, 6, 6> Mpp = M.topLeftCorner<6, 6>();
        Mpp.diagonal().array() += 1e-9;
        const Eigen::MatrixXd Sg = M.bottomRightCorner(n, n) - M.bottomLeftCorner(n, 6) * Mpp.ldlt().solve(M.topRightCorner(6, n));
        Eigen::MatrixXd A = Sg;
        A.diagonal().array() += lam;
        const Eigen::VectorXd a = perf.weights(f);
        ridgeBias += (A.ldlt().solve(Sg * a) - a) / F;
        const Eigen::VectorXd d = Sg.diagonal().cwiseMax(1e-12).cwiseSqrt();
        corr += (d.cwiseInverse().asDiagonal() * Sg * d.cwiseInverse().asDiagonal()) / F;
        schurDiag += Sg.diagonal() / F;
    }
    std::vector<int> bo(n);
    for (int k = 0; k < n; ++k) bo[k] = k;
    std::sort(bo.begin(), bo.end(), [&](int a, int b) { return std::abs(sc.shapeBias[a]) > std::abs(sc.shapeBias[b]); });
    std::printf("    ridge %.4g mm^2 alone (noise free, unbounded, true pose): predicted bias vs measured; S_ii = the shape's "
                "depth information after the rigid motion (mm^2 per unit^2 per vertex), indep^2 = after the other shapes too; "
                "most correlated shapes in S:\n", lam);
    for (int j = 0; j < std::min(8, n); ++j) {
        const int k = bo[j];
        std::vector<int> po;
        for (int q = 0; q < n; ++q)
            if (q != k) po.push_back(q);
        std::partial_sort(po.begin(), po.begin() + 3, po.end(),
                          [&](int a, int b) { return std::abs(corr(k, a)) > std::abs(corr(k, b)); });
        std::printf("      %-18s measured %+.3f, ridge %+.3f; S_ii %.4f, indep^2 %.4f;", person.names[k].c_str(),
                    sc.shapeBias[k], ridgeBias[k], schurDiag[k], ob.independentMm[k] * ob.independentMm[k]);
        for (int q = 0; q < 3; ++q) std::printf(" %s %+.2f", person.names[po[q]].c_str(), corr(k, po[q]));
        std::printf("\n");
    }
}

// The built rig's own geometry against the person's (same topology, rig frame, mm):
// the neutral (all vertices, and the template + fitted identity modes alone when
// `identity` is given), and the deltas of the captured shapes and of the others.
void rigGeometry(const Rig& person, const Rig& built, const std::vector<std::string>& captured, const Rig& templ,
                 const std::vector<Eigen::MatrixX3d>& modes, const Eigen::VectorXd& identity) {
    if (built.numVertices() != person.numVertices()) return;
    const double mm = millimetresPerUnit(person.neutral.units);
    auto meanDist = [&](const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b) { return mm * (a - b).rowwise().norm().mean(); };
    const Eigen::Isometry3d A = rigidAlign(built.neutral.vertices, person.neutral.vertices);
    Eigen::MatrixX3d aligned = built.neutral.vertices;
    for (int v = 0; v < aligned.rows(); ++v) aligned.row(v) = (A * Eigen::Vector3d(aligned.row(v).transpose())).transpose();
    std::printf("  built rig vs the person's (same topology, rig frame): neutral %.2f mm mean vertex distance (%.2f after "
                "a rigid alignment of %.2f deg, %.2f mm)",
                meanDist(built.neutral.vertices, person.neutral.vertices), meanDist(aligned, person.neutral.vertices),
                Eigen::AngleAxisd(A.linear()).angle() * 180 / M_PI, mm * A.translation().norm());
    if (identity.size() > 0 && identity.size() <= static_cast<Eigen::Index>(modes.size())) {
        Eigen::MatrixX3d m = templ.neutral.vertices;
        for (Eigen::Index k = 0; k < identity.size(); ++k) m += identity[k] * modes[k];
        std::printf(" (template + %d fitted identity modes alone %.2f mm)", static_cast<int>(identity.size()),
                    meanDist(m, person.neutral.vertices));
    }
    double dc = 0, du = 0, tc = 0;
    int nc = 0, nu = 0;
    for (int k = 0; k < built.numShapes(); ++k) {
        const int j = person.find(built.names[k]);
        if (j < 0) continue;
        const double e = meanDist(built.deltas[k], person.deltas[j]);
        if (std::find(captured.begin(), captured.end(), built.names[k]) != captured.end()) {
            dc += e, ++nc;
            const int t = templ.find(built.names[k]);
            if (t >= 0) tc += meanDist(templ.deltas[t], person.deltas[j]);
        } else {
            du += e, ++nu;
        }
    }
    std::printf("; deltas of %d captured shapes %.2f mm (the template's own %.2f), of %d others %.2f mm\n", nc,
                dc / std::max(1, nc), tc / std::max(1, nc), nu, du / std::max(1, nu));
    // Where the captured deltas' error lies (camera-facing vertices of the person's neutral): where
    // the true shape moves (|delta| > 0.3 mm), where it does not (< 0.05 mm: error there bleeds
    // into a region the shape should leave alone), and its rough part (the error minus its
    // 10-step Laplacian smoothing: sensor noise copied into the shape).
    const Eigen::MatrixX3d pn = person.neutral.hasNormals() ? person.neutral.normals
                                                             : computeVertexNormals(person.neutral.vertices, person.neutral.triangles);
    LaplacianSmoothOptions lo;
    lo.iterations = 10;
    lo.fixBoundary = false;
    // The neutral's own error (aligned built neutral -> the person's), along the person's normals:
    // a delta whose normal error follows it (coefficient beta) carries a correction of the
    // neutral, which co-activated shapes then apply several times over.
    Eigen::VectorXd eN(person.numVertices());
    for (int v = 0; v < person.numVertices(); ++v) eN[v] = mm * pn.row(v).dot(person.neutral.vertices.row(v) - aligned.row(v));
    double sm = 0, ss = 0, sr = 0, cm = 0, cs = 0, cr = 0, sb = 0;
    double byZ[4] = {0, 0, 0, 0};  // error by the neutral normal's z: < 0, 0-0.3, 0.3-0.6, >= 0.6
    long nZ[4] = {0, 0, 0, 0};
    std::string worst;
    double worstStatic = -1;
    for (int k = 0; k < built.numShapes(); ++k) {
        const int j = person.find(built.names[k]);
        if (j < 0 || std::find(captured.begin(), captured.end(), built.names[k]) == captured.end()) continue;
        const Eigen::MatrixX3d err = built.deltas[k] - person.deltas[j];
        const Eigen::MatrixXd rough = Eigen::MatrixXd(err) - laplacianSmooth(person.neutral.vertices, person.neutral.triangles,
                                                                            Eigen::MatrixXd(err), lo).values;
        double m = 0, st = 0, r = 0, num = 0, den = 0;
        int nm = 0, ns = 0, nr = 0;
        double back = 0;
        int nb = 0;
        for (int v = 0; v < err.rows(); ++v) {
            const int bin = pn(v, 2) < 0 ? 0 : pn(v, 2) < 0.3 ? 1 : pn(v, 2) < 0.6 ? 2 : 3;
            byZ[bin] += mm * err.row(v).norm(), ++nZ[bin];
            if (pn(v, 2) < 0) {
                back += mm * err.row(v).norm(), ++nb;
                continue;
            }
            const double en = mm * pn.row(v).dot((A.linear() * err.row(v).transpose()).transpose());
            num += en * eN[v], den += eN[v] * eN[v];
            const double d = mm * person.deltas[j].row(v).norm(), e = mm * err.row(v).norm();
            if (d > 0.3) m += e, ++nm;
            if (d < 0.05) st += e, ++ns;
            r += mm * rough.row(v).norm(), ++nr;
        }
        m /= std::max(1, nm), st /= std::max(1, ns), r /= std::max(1, nr);
        const double beta = num / std::max(1e-12, den);
        sm += m, ss += st, sr += r, sb += beta, ++cm, ++cs, ++cr;
        if (st > worstStatic) worstStatic = st, worst = built.names[k];
        if (gRigGeometryShapes)
            std::printf("    %-18s moving %.2f mm (%d v), static %.2f mm (%d v), rough %.3f mm, beta %+.3f, facing away %.2f mm (%d v)\n",
                        built.names[k].c_str(), m, nm, st, ns, r, beta, back / std::max(1, nb), nb);
    }
    if (cm > 0)
        std::printf("  captured deltas' error: where the true shape moves %.2f mm, where it does not %.2f mm (worst %s %.2f), "
                    "rough part %.3f mm, normal error along the neutral's error: beta %+.3f (camera-facing vertices, mean over shapes)\n",
                    sm / cm, ss / cs, worst.c_str(), worstStatic, sr / cr, sb / cm);
    if (cm > 0)
        std::printf("  captured deltas' error by the neutral normal's z (rig frame; z < 0 faces away from a frontal camera): "
                    "< 0 %.2f mm, 0-0.3 %.2f, 0.3-0.6 %.2f, >= 0.6 %.2f\n",
                    byZ[0] / std::max(1L, nZ[0]), byZ[1] / std::max(1L, nZ[1]), byZ[2] / std::max(1L, nZ[2]),
                    byZ[3] / std::max(1L, nZ[3]));
}

// The 20 expressions the pipeline captures (--real-pipeline 20), in capture order.
std::vector<std::string> pipelineExpressions() {
    return {"jawOpen", "mouthSmile_L", "mouthSmile_R", "mouthLowerDown_L", "mouthLowerDown_R", "eyeBlink_L", "eyeBlink_R",
            "eyeWide_L", "eyeWide_R", "browInnerUp_L", "browInnerUp_R", "browOuterUp_L", "browOuterUp_R", "browDown_L",
            "browDown_R", "mouthFunnel", "mouthPucker", "cheekSquint_L", "cheekSquint_R", "mouthClose"};
}

// `rig` with only the shapes named in `names` it has, in that order.
Rig cutRig(const Rig& rig, const std::vector<std::string>& names) {
    Rig cut = rig;
    cut.names.clear();
    cut.deltas.clear();
    for (const auto& nm : names)
        if (rig.find(nm) >= 0) cut.names.push_back(nm), cut.deltas.push_back(rig.deltas[rig.find(nm)]);
    return cut;
}

// dlib landmarks on every rendered RGB frame through an RgbLandmarker, with their error against the
// projected true landmark vertices (17-67; the jaw contour is not used).
struct LandmarkRun {
    std::vector<Frame> frames;
    RgbLandmarkStats stats;
    double cpuMsPerFrame() const { return 1000.0 * stats.cpuSeconds / std::max<long long>(1, stats.frames); }
};

bool gLandmarkTiming = false;  // --lm-timing: pairedLandmarkTiming
int gCascadeLevels = 0;  // --lm-levels: the shape predictor's cascade levels (0: useDlibTrackingOptions's)

LandmarkRun annotateAll(const bench::RealPerformance& perf, const std::vector<Frame>& fs, const RgbLandmarkOptions& opt,
                        const char* label, int cascadeLevels = gCascadeLevels) {
    DlibLandmarkOptions dopt;
    dopt.cascadeLevels = cascadeLevels;
    useDlibTrackingOptions(dopt);  // 12 of 15 levels unless --lm-levels says otherwise
    RgbLandmarker lm(std::make_unique<DlibLandmarkDetector>(dopt), opt);
    LandmarkRun run;
    run.frames = fs;
    double errPx = 0, worstPx = 0, groupErr[5] = {0, 0, 0, 0, 0};
    Eigen::Vector2d groupBias[5];
    for (auto& g : groupBias) g.setZero();
    int errN = 0, groupN[5] = {0, 0, 0, 0, 0};
    auto groupOf = [](int l) { return l < 27 ? 0 : l < 36 ? 1 : l < 48 ? 2 : l < 60 ? 3 : 4; };
    const Intrinsics& K = fs[0].intrinsics;
    for (int i = 0; i < perf.size(); ++i) {
        if (!lm.annotate(run.frames[i])) continue;
        const Eigen::MatrixX3d P = perf.cameraVertices(i);
        double frameErr = 0;
        for (int l = 17; l < 68; ++l) {
            const Eigen::Vector2d e = run.frames[i].landmarks[l] - K.project(P.row(perf.person().landmarkVertices[l]).transpose());
            errPx += e.norm(), ++errN, frameErr += e.norm() / 51;
            groupErr[groupOf(l)] += e.norm(), groupBias[groupOf(l)] += e, ++groupN[groupOf(l)];
        }
        worstPx = std::max(worstPx, frameErr);
    }
    run.stats = lm.stats();
    std::printf("  dlib, %s: %s; error vs the true landmark vertices (17-67) mean %.2f px, worst frame %.2f px\n", label,
                run.stats.report().c_str(), errPx / std::max(1, errN), worstPx);
    const char* gname[5] = {"brows", "nose", "eyes", "outer lips", "inner lips"};
    std::printf("     by group (mean |e| px, mean e):");
    for (int g = 0; g < 5; ++g)
        std::printf(" %s %.2f (%+.1f %+.1f)", gname[g], groupErr[g] / std::max(1, groupN[g]),
                    groupBias[g].x() / std::max(1, groupN[g]), groupBias[g].y() / std::max(1, groupN[g]));
    std::printf("\n");
    return run;
}

// The landmark stage's cost at several cascade-level counts, the landmarkers run in lockstep (each
// frame through every one before the next frame), so that a load change on this shared machine
// hits all of them alike: thread CPU per frame of each, and its ratio to the first.
void pairedLandmarkTiming(const std::vector<Frame>& fs, const RgbLandmarkOptions& opt, const std::vector<int>& levels) {
    std::vector<std::unique_ptr<RgbLandmarker>> lms;
    for (int l : levels) {
        DlibLandmarkOptions d;
        d.cascadeLevels = l;
        lms.push_back(std::make_unique<RgbLandmarker>(std::make_unique<DlibLandmarkDetector>(d), opt));
    }
    for (int rep = 0; rep < 2; ++rep)
        for (const Frame& f0 : fs)
            for (auto& lm : lms) {
                Frame f = f0;
                lm->annotate(f);
            }
    std::printf("  landmark stage in lockstep (2 passes over the frames, thread CPU per frame):");
    const double first = lms[0]->stats().cpuSeconds / std::max<long long>(1, lms[0]->stats().frames);
    for (size_t k = 0; k < lms.size(); ++k) {
        const RgbLandmarkStats& st = lms[k]->stats();
        const double ms = 1000.0 * st.cpuSeconds / std::max<long long>(1, st.frames);
        std::printf(" %d levels %.3f ms (shape steps and searches; searches %.3f) x%.2f;", levels[k], ms,
                    1000.0 * st.searchCpuSeconds / std::max<long long>(1, st.frames), ms / std::max(1e-12, 1000.0 * first));
    }
    std::printf("\n");
}

void realCase(const Rig& ictRig, const std::string& ictDir, int frames, const TrackerOptions& opt) {
    bench::RealPerformanceOptions ro;
    ro.frames = frames;
    ro.seed = gSeed;
    ro.noise = gNoise;
    ro.identityModes = gRealModes;
    ro.identityScale = gIdentityScale;
    ro.expressionVariation = gExpressionVariation;
    const auto tg = std::chrono::steady_clock::now();
    const bench::RealPerformance perf(ictRig, ictDir, ro);
    std::vector<Frame> fs;
    for (int i = 0; i < perf.size(); ++i) fs.push_back(perf.frame(i));
    const double genS = std::chrono::duration<double>(std::chrono::steady_clock::now() - tg).count();
    double yaw0 = 1e9, yaw1 = -1e9, tx0 = 1e9, tx1 = -1e9, rmax = 0;
    for (int i = 0; i < perf.size(); ++i) {
        rmax = std::max(rmax, Eigen::AngleAxisd(perf.pose(i).linear() * perf.pose(0).linear().transpose()).angle() * 180 / M_PI);
        tx0 = std::min(tx0, perf.pose(i).translation().x()), tx1 = std::max(tx1, perf.pose(i).translation().x());
        (void)yaw0, (void)yaw1;
    }
    double meanW = 0;
    for (int i = 0; i < perf.size(); ++i) meanW += perf.weights(i).mean() / perf.size();
    std::printf("  mean true weight %.3f\n", meanW);
    int multi = 0;
    for (int i = 0; i < perf.size(); ++i) multi = std::max(multi, static_cast<int>((perf.weights(i).array() > 0.5).count()));
    std::printf("real performance: seed %u, %d frames, identity %d modes, %d of %d shapes driven above 0.01, up to %d "
                "shapes above 0.5 at once, head rotation up to %.1f deg from frame 0, x range %.1f mm; generated in %.1f s\n",
                gSeed, perf.size(), ro.identityModes, perf.drivenShapes(), perf.person().numShapes(), multi, rmax,
                1000 * (tx1 - tx0), genS);
    if (!gWriteTum.empty()) {
        perf.writeTum(gWriteTum);
        std::printf("  wrote TUM folder %s\n", gWriteTum.c_str());
    }
    TrackerOptions o = opt;
    o.reconstruct = true;
    if (!gRealOnlyExact) {
        const RealScore still = trackReal(perf, perf.person(), o, true, fs);
        printReal("still face (true neutral, true pose)", still);
        const RealScore gen = trackReal(perf, ictRig, o, false, fs);
        printReal("generic ICT rig (57)", gen);
    }
    const RealScore ex = trackReal(perf, perf.person(), o, false, fs);
    printReal("exact rig (57)", ex);
    printShapes(perf.person(), ex);
    if (gLagFrames > 0) {  // the same tracker, its output published gLagFrames frames late (FixedLagSmoother)
        const RealScore exg = trackReal(perf, perf.person(), o, false, fs, gLagFrames);
        printReal(("exact rig, fixed lag " + std::to_string(gLagFrames)).c_str(), exg);
        printShapes(perf.person(), exg);
    }
    Observability obs;
    if (gShapeReport) {
        obs = shapeObservability(perf, fs);
        printShapeReport(perf, obs, ex);
    }
    for (const auto& t : gTry) {  // A/B rows on the same frames; CPU ratio against the row above
        const RealScore r = trackReal(perf, perf.person(), withFlags(o, t), false, fs);
        printReal(("exact rig, " + t).c_str(), r);
        printShapes(perf.person(), r);
        std::printf("     CPU time vs exact rig (57): x%.2f; %.2f fit rounds per frame (%.2f)\n", r.cpuMs / std::max(1e-9, ex.cpuMs),
                    r.rounds, ex.rounds);
        if (gShapeReport) printShapeReport(perf, obs, r, false);
    }
    if (!gRealOnlyExact) {
        TrackerOptions o0 = o;
        o0.sparsity = 0;
        const RealScore ex0 = trackReal(perf, perf.person(), o0, false, fs);
        printReal("exact rig, sparsity 0", ex0);
        printShapes(perf.person(), ex0);
    }
    std::vector<Frame> fl;  // frames with dlib landmarks (--rgb-landmarks)
    TrackerOptions ol = o;
    if (gRgbLandmarks) {  // dlib on each rendered RGB frame (tracked box), then the landmark term
        // As face-track run with dlib's landmarks (useDlibLandmarkTerm: weight 0.005, learned offset over
        // 30 frames, Huber 3 px), unless --landmark-weight / --landmark-bias / --landmark-huber say otherwise.
        {
            TrackerOptions d = ol;
            useDlibLandmarkTerm(d, ol.landmarkWeight);
            ol.landmarkWeight = d.landmarkWeight;
            if (!gLandmarkBiasSet) ol.landmarkBiasFrames = d.landmarkBiasFrames;
            if (!(ol.landmarkHuberPx > 0)) ol.landmarkHuberPx = d.landmarkHuberPx;
        }
        const LandmarkRun lr = annotateAll(perf, fs, gLandmarkOpt, "tracked box (default)");
        fl = lr.frames;
        const double lmMs = lr.cpuMsPerFrame();
        const RealScore exl = trackReal(perf, perf.person(), ol, false, fl);
        printReal("exact rig + dlib landmarks", exl);
        printShapes(perf.person(), exl);
        if (gLagFrames > 0) {
            const RealScore exg = trackReal(perf, perf.person(), ol, false, fl, gLagFrames);
            printReal(("exact rig + dlib, fixed lag " + std::to_string(gLagFrames)).c_str(), exg);
            printShapes(perf.person(), exg);
            std::printf("     latency %d frames (%.0f ms at 30 fps); CPU time vs exact rig + dlib landmarks: x%.2f\n", gLagFrames,
                        gLagFrames * 1000.0 / 30, exg.cpuMs / std::max(1e-9, exl.cpuMs));
        }
        if (gShapeReport) printShapeReport(perf, obs, exl);
        for (const auto& t : gTry) {
            const RealScore r = trackReal(perf, perf.person(), withFlags(ol, t), false, fl);
            printReal(("exact rig + dlib, " + t).c_str(), r);
            printShapes(perf.person(), r);
            std::printf("     CPU time vs exact rig + dlib landmarks: x%.2f\n", r.cpuMs / std::max(1e-9, exl.cpuMs));
            if (gShapeReport) printShapeReport(perf, obs, r, false);
        }
        // The per-frame total with the 20 expressions of the pipeline (the exact rig cut to them) and all 57.
        const Rig cut20 = cutRig(perf.person(), pipelineExpressions());
        const RealScore c20 = trackReal(perf, cut20, o, false, fs), c20l = trackReal(perf, cut20, ol, false, fl);
        printReal("exact rig cut to 20 expressions", c20);
        printReal("  ... + dlib landmarks", c20l);
        std::printf("  per frame, landmarks included (CPU of this thread): %.2f ms for 20 shapes = tracker %.2f + "
                    "landmarks %.2f (tracker alone %.2f); %.2f ms for 57 = tracker %.2f + landmarks %.2f (tracker alone "
                    "%.2f)\n",
                    c20l.cpuMs + lmMs, c20l.cpuMs, lmMs, c20.cpuMs, exl.cpuMs + lmMs,
                    exl.cpuMs, lmMs, ex.cpuMs);
        if (gLandmarkTiming) pairedLandmarkTiming(fs, gLandmarkOpt, {15, 12, 10});
        if (gCascadeLevels == 0) {  // the baseline: the shape predictor's 15 cascade levels (before issue 19's speed work)
            const LandmarkRun fr = annotateAll(perf, fs, gLandmarkOpt, "all 15 cascade levels", 15);
            const RealScore exf = trackReal(perf, perf.person(), ol, false, fr.frames);
            printReal("exact rig + dlib (15 levels)", exf);
            std::printf("     landmark CPU per frame: %.2f ms with 15 levels, %.2f with the default: x%.2f\n", fr.cpuMsPerFrame(),
                        lmMs, lmMs / std::max(1e-9, fr.cpuMsPerFrame()));
        }
        {  // the baseline: dlib's face search on every frame (RgbLandmarkOptions::trackBox off)
            RgbLandmarkOptions so = gLandmarkOpt;
            so.trackBox = false;
            const LandmarkRun sr = annotateAll(perf, fs, so, "face search on every frame");
            const RealScore exs = trackReal(perf, perf.person(), ol, false, sr.frames);
            printReal("exact rig + dlib (search each frame)", exs);
        }
        if (!gRealOnlyExact) {
            const RealScore genl = trackReal(perf, ictRig, ol, false, fl);
            printReal("generic ICT rig + dlib landmarks", genl);
        }
    }
    if (gRealPipeline > 0) {  // scan sets of the person -> buildRig (template ICT) -> tracking
        std::vector<std::string> ex = pipelineExpressions();
        if (gRealPipeline > static_cast<int>(ex.size())) {
            ex.clear();
            for (const auto& nm : perf.person().names)
                if (nm.rfind("PupilDilate", 0) != 0 && nm.rfind("cheekRaiser", 0) != 0) ex.push_back(nm);
        } else {
            ex.resize(gRealPipeline);
        }
        const auto tb = std::chrono::steady_clock::now();
        // A folder of this process's own (two runs at once must not clobber each other's scans),
        // removed when this block ends, thrown out of or not.
        std::string tmpl = (std::filesystem::temp_directory_path() / "track_bench_scans_XXXXXX").string();
        if (!mkdtemp(tmpl.data())) std::perror("track_bench: mkdtemp"), std::exit(1);
        const std::string dir = tmpl;
        struct RemoveDir {
            std::string path;
            ~RemoveDir() {
                std::error_code ec;
                std::filesystem::remove_all(path, ec);
            }
        } removeDir{dir};
        std::vector<std::string> scans = ex;
        scans.insert(scans.begin(), "neutral");
        writeScanSet(dir, perf.person(), scans, ScanSetOptions{}, CaptureOptions{}, gSeed);
        RigBuildOptions bo = gBuild;
        bo.addTemplateShapes = true;  // the captured-only rig is its first shapes (tracked below too)
        const RigBuildResult built = buildRig(loadRigTemplate(ictDir), dir, bo);
        const double bs = std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count();
        std::printf("  pipeline: %zu expression scan sets -> buildRig (template ICT, template shapes added, expression "
                    "prior %g, expression refinement %s, its view gate cos %g) in %.0f s: %s\n",
                    ex.size(), bo.expression.weights.regularization, bo.expression.refine ? "on" : "off",
                    bo.expression.refinement.minViewCos, bs,
                    built.report().c_str());
        if (!gSaveRig.empty()) writeRigFolder(gSaveRig, built.rig, built.info), std::printf("  wrote %s\n", gSaveRig.c_str());
        rigGeometry(perf.person(), built.rig, ex, ictRig, loadIctIdentityModes(ictDir, 10), built.neutralFit.identity);
        std::printf("  identity coefficients: true");
        for (Eigen::Index k = 0; k < perf.identity().size(); ++k) std::printf(" %+.2f", perf.identity()[k]);
        std::printf("; fitted");
        for (Eigen::Index k = 0; k < built.neutralFit.identity.size(); ++k) std::printf(" %+.2f", built.neutralFit.identity[k]);
        std::printf("\n  %s\n", built.neutralFit.report().c_str());
        Rig capturedOnly = built.rig;  // the paper's rig: the captured expressions only
        capturedOnly.names.resize(built.rig.numShapes() - built.templateShapes);
        capturedOnly.deltas.resize(capturedOnly.names.size());
        char label[96];
        const RealScore bc = trackReal(perf, capturedOnly, o, false, fs);
        std::snprintf(label, sizeof label, "built rig (%d captured)", capturedOnly.numShapes());
        printReal(label, bc);
        const RealScore b = trackReal(perf, built.rig, o, false, fs);
        std::snprintf(label, sizeof label, "built rig (%d captured + %d template)", capturedOnly.numShapes(),
                      built.templateShapes);
        printReal(label, b);
        printShapes(perf.person(), b);
        if (!fl.empty()) {
            const RealScore bl = trackReal(perf, built.rig, ol, false, fl);
            printReal("  ... + dlib landmarks", bl);
        }
    }
    if (!gRealRig.empty()) {
        RigFolderInfo builtInfo;
        const Rig built = readRigFolder(gRealRig, &builtInfo);
        std::vector<std::string> captured;  // the shapes a capture gave (the manifest's sources: <captures>/<name>)
        for (const auto& src : builtInfo.sources) captured.push_back(std::filesystem::path(src).filename().string());
        rigGeometry(perf.person(), built, captured, ictRig, {}, Eigen::VectorXd());
        {  // the floor for a rig with these shapes: the person's exact rig cut to the same names
            const Rig cut = cutRig(perf.person(), built.names);
            const RealScore c = trackReal(perf, cut, o, false, fs);
            printReal("exact rig cut to the built rig's shapes", c);
            if (!fl.empty()) printReal("  ... + dlib landmarks", trackReal(perf, cut, ol, false, fl));
        }
        const RealScore b = trackReal(perf, built, o, false, fs);
        printReal(("rig " + gRealRig).c_str(), b);
        printShapes(perf.person(), b);
        if (!fl.empty()) {
            const RealScore bl = trackReal(perf, built, ol, false, fl);
            printReal(("rig " + gRealRig + " + dlib landmarks").c_str(), bl);
            printShapes(perf.person(), bl);
        }
    }
}
}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(1);
    int frames = 300;
    bool doAcc = true, doSpeed = true, doDiag = false, doPipeline = false;
    std::string ict = std::string(WRINKLE_SOURCE_DIR) + "/../shared/data/ict-facekit";
    TrackerOptions topt;
    // The pipeline's build (--real-pipeline): face-track build-rig --template-shapes --expression-prior 3
    // --no-expression-refine, the settings measured best there (README "Tracking").
    gBuild.expression.weights.regularization = 3.0;
    gBuild.expression.refine = false;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--no-noise")) gNoise = false;
        if (trackerFlag(argc, argv, i, topt)) continue;
        if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) gSeed = static_cast<unsigned>(std::atoi(argv[++i]));
        if (!std::strcmp(argv[i], "--landmarks") && i + 1 < argc) gLandmarkNoise = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--fast-turn") && i + 1 < argc) gFastTurn = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--accuracy-only")) doSpeed = false;
        else if (!std::strcmp(argv[i], "--speed-only")) doAcc = false;
        else if (!std::strcmp(argv[i], "--ict") && i + 1 < argc) ict = argv[++i];
        else if (!std::strcmp(argv[i], "--diagnose")) doDiag = true;
        else if (!std::strcmp(argv[i], "--lag") && i + 1 < argc) gLagFrames = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--lag-sigma") && i + 1 < argc) gLagSigma = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--conditioning")) gConditioning = true;
        else if (!std::strcmp(argv[i], "--pipeline")) doPipeline = true;
        else if (!std::strcmp(argv[i], "--real")) gReal = true;
        else if (!std::strcmp(argv[i], "--rgb-landmarks")) gRgbLandmarks = true;
        else if (!std::strcmp(argv[i], "--shape-report")) gShapeReport = true;
        else if (!std::strcmp(argv[i], "--try") && i + 1 < argc) gTry.push_back(argv[++i]);
        else if (!std::strcmp(argv[i], "--trace-frames") && i + 1 < argc)
            std::sscanf(argv[++i], "%d:%d", &gTraceFrom, &gTraceTo);
        else if (!std::strcmp(argv[i], "--trace") && i + 1 < argc) {
            std::stringstream ss(argv[++i]);
            for (std::string nm; std::getline(ss, nm, ',');) gTrace.push_back(nm);
        }
        else if (!std::strcmp(argv[i], "--lm-search-px") && i + 1 < argc) gLandmarkOpt.searchFacePx = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--lm-redetect") && i + 1 < argc) gLandmarkOpt.redetectEvery = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--lm-margin") && i + 1 < argc) gLandmarkOpt.boxMargin = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--lm-every") && i + 1 < argc) gLandmarkOpt.shapeEvery = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--lm-levels") && i + 1 < argc) gCascadeLevels = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--lm-timing")) gLandmarkTiming = true;
        else if (!std::strcmp(argv[i], "--real-exact-only")) gReal = gRealOnlyExact = true;
        else if (!std::strcmp(argv[i], "--write-tum") && i + 1 < argc) gWriteTum = argv[++i];
        else if (!std::strcmp(argv[i], "--real-rig") && i + 1 < argc) gRealRig = argv[++i];
        else if (!std::strcmp(argv[i], "--save-rig") && i + 1 < argc) gSaveRig = argv[++i];
        else if (!std::strcmp(argv[i], "--real-pipeline") && i + 1 < argc) gRealPipeline = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--identity-modes") && i + 1 < argc) gRealModes = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--identity-scale") && i + 1 < argc) gIdentityScale = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--person-variation") && i + 1 < argc) gExpressionVariation = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--rig-geometry-shapes")) gRigGeometryShapes = true;
        else if (!std::strcmp(argv[i], "--rig-expr-view-cos") && i + 1 < argc) gBuild.expression.refinement.minViewCos = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--rig-expr-fade") && i + 1 < argc) gBuild.expression.refinement.fadeWeight = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--rig-expr-smooth") && i + 1 < argc) gBuild.expression.refinement.smoothIterations = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--rig-expr-refine") && i + 1 < argc) gBuild.expression.refine = std::atoi(argv[++i]) != 0;
        else if (!std::strcmp(argv[i], "--rig-neutral-refine") && i + 1 < argc) gBuild.neutral.refine = std::atoi(argv[++i]) != 0;
        else if (!std::strcmp(argv[i], "--rig-identity-reg") && i + 1 < argc) gBuild.neutral.identity.regularization = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--rig-expr-weights") && i + 1 < argc) gBuild.expression.fitTemplateWeights = std::atoi(argv[++i]) != 0;
        else if (!std::strcmp(argv[i], "--rig-expr-reg") && i + 1 < argc) gBuild.expression.weights.regularization = std::atof(argv[++i]);
    }
    gOpt = topt;
    const Rig face = builtinFace();
    const bool haveIct = std::filesystem::exists(ict + "/generic_neutral_mesh.obj");
    Rig ictRig;
    if (haveIct) ictRig = loadIctRig(ict);
    if (gConditioning && haveIct) {
        conditioning(ictRig, "ICT-FaceKit (57)");
        return 0;
    }
    if (gReal) {
        if (!haveIct) {
            std::printf("real: skipped (no %s)\n", ict.c_str());
            return 0;
        }
        realCase(ictRig, ict, frames == 300 ? 335 : frames, topt);
        return 0;
    }
    if (doPipeline) {  // a rig built from rendered captures tracks the true person (full grid, 3 scan frames per view)
        test::PipelineRigOptions po;
        po.columns = 121;
        po.rows = 101;
        po.framesPerView = 3;
        po.frames = frames;
        po.fastTurnDeg = gFastTurn;
        po.tracker = topt;
        po.landmarkNoisePx = gLandmarkNoise;
        po.expressions = {"smile", "mouthOpen", "browRaiser", "browLower", "cheekBlow", "jawLeft", "lipPucker", "eyeBlinkLeft"};
        test::runPipelineRigCase(po);
        return 0;
    }
    if (doDiag) {
        diagnose(face, "built-in face", frames, topt);
        if (haveIct) diagnose(ictRig, "ICT-FaceKit (57)", frames, topt);
        return 0;
    }
    if (doAcc) {
        accuracy(face, "built-in face", frames, topt);
        if (gLagFrames > 0) accuracy(face, "built-in face", frames, topt, gLagFrames);
        if (haveIct) {
            accuracy(ictRig, "ICT-FaceKit (57)", frames, topt);
            if (gLagFrames > 0) accuracy(ictRig, "ICT-FaceKit (57)", frames, topt, gLagFrames);
        } else {
            std::printf("accuracy ICT-FaceKit: skipped (no %s)\n", ict.c_str());
        }
    }
    if (doSpeed) {
        const int sf = std::min(frames, 120);
        if (haveIct) {
            speed(withShapes(ictRig, 20), "ICT-FaceKit, first 20 shapes", sf);
            speed(ictRig, "ICT-FaceKit, 57 shapes", sf);
        }
        speed(withShapes(face, 20), "built-in face padded to 20", sf);
        speed(withShapes(face, 57), "built-in face padded to 57", sf);
    }
    return 0;
}
