// Tracker benchmark: accuracy on a rendered performance with Kinect-like noise
// (ground truth known) and per-stage speed at 640x480 with rigs of 20 and 57
// blendshapes, one thread. Not run by ctest.
//   track_bench [--frames N] [--accuracy-only] [--speed-only] [--ict DIR]
#include <opencv2/core.hpp>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "track_sequence.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/ict_rig.hpp"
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

void accuracy(const Rig& rig, const std::string& label, int frames, const TrackerOptions& opt) {
    test::PerformanceOptions po;
    po.frames = frames;
    po.noise = gNoise;
    po.fastTurnDeg = gFastTurn;
    test::Performance perf(rig, po);
    Tracker tracker(rig, opt);
    test::TrackScore score;
    TrackTimings sum;
    int initFrames = 0;
    for (int i = 0; i < perf.size(); ++i) {
        const Frame f = perf.frame(i);
        const TrackResult r = tracker.track(f);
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
                label.c_str(), score.frames, rig.numShapes(), static_cast<int>(perf.activeShapes().size()),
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
    test::Performance perf(rig, po);
    std::vector<Frame> fs;
    for (int i = 0; i < frames; ++i) fs.push_back(perf.frame(i));
    Tracker tracker(rig, gOpt);
    TrackTimings sum;
    int n = 0;
    double cpu = 0;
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
            cpu += c1 - c0;
            ++n;
        }
    }
    const double k = 1.0 / std::max(1, n);
    std::printf("speed %-30s %2d shapes, %5d vertices, 640x480: smoothing %.3f, icp %.3f, correspondences %.3f, "
                "nnls %.3f, reconstruction %.3f, total %.3f ms/frame wall = %.0f fps; thread CPU %.3f ms/frame = %.0f fps (%d frames)\n",
                label.c_str(), rig.numShapes(), rig.numVertices(), sum.smoothing * k, sum.icp * k,
                sum.correspondences * k, sum.nnls * k, sum.reconstruction * k, sum.total * k, 1000.0 / (sum.total * k),
                cpu * k, 1000.0 / (cpu * k), n);
}

}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(1);
    int frames = 300;
    bool doAcc = true, doSpeed = true;
    std::string ict = std::string(WRINKLE_SOURCE_DIR) + "/../shared/data/ict-facekit";
    TrackerOptions topt;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--no-noise")) gNoise = false;
        if (!std::strcmp(argv[i], "--k") && i + 1 < argc) topt.smoothing.frames = std::atoi(argv[++i]);
        if (!std::strcmp(argv[i], "--no-filter")) topt.poseFilter.enabled = false;
        if (!std::strcmp(argv[i], "--refine") && i + 1 < argc) topt.poseRefinements = std::atoi(argv[++i]);
        if (!std::strcmp(argv[i], "--oe-min") && i + 1 < argc)
            topt.poseFilter.translationMinCutoff = topt.poseFilter.rotationMinCutoff = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--oe-beta-r") && i + 1 < argc) topt.poseFilter.rotationBeta = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--oe-beta-t") && i + 1 < argc) topt.poseFilter.translationBeta = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--one-euro")) topt.poseFilter.kind = PoseFilterOptions::Kind::OneEuro;
        if (!std::strcmp(argv[i], "--level-gain") && i + 1 < argc) topt.poseFilter.levelGain = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--trend-gain") && i + 1 < argc) topt.poseFilter.trendGain = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--decay") && i + 1 < argc) topt.smoothing.decay = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--gate") && i + 1 < argc) topt.smoothing.maxDeviation = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--reg") && i + 1 < argc) topt.regularization = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--fit-iterations") && i + 1 < argc) topt.fitIterations = std::atoi(argv[++i]);
        if (!std::strcmp(argv[i], "--smoothness") && i + 1 < argc) topt.smoothness = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--fast-turn") && i + 1 < argc) gFastTurn = std::atof(argv[++i]);
        if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--accuracy-only")) doSpeed = false;
        else if (!std::strcmp(argv[i], "--speed-only")) doAcc = false;
        else if (!std::strcmp(argv[i], "--ict") && i + 1 < argc) ict = argv[++i];
    }
    gOpt = topt;
    const Rig face = builtinFace();
    const bool haveIct = std::filesystem::exists(ict + "/generic_neutral_mesh.obj");
    Rig ictRig;
    if (haveIct) ictRig = loadIctRig(ict);
    if (doAcc) {
        accuracy(face, "built-in face", frames, topt);
        if (haveIct) accuracy(ictRig, "ICT-FaceKit (57)", frames, topt);
        else std::printf("accuracy ICT-FaceKit: skipped (no %s)\n", ict.c_str());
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
