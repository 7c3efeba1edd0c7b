// face-track: real-time facial performance capture from an RGB-D stream (paper 4.1).
//   face-track run --rig RIG --source tum:DIR|images:DIR|oni:FILE|openni2[:URI] --out DIR
//   face-track record --source openni2[:URI] --out FILE.oni (cmd_record.cpp)
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "run_landmarks.hpp"
#include "run_wrinkles.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/rig_template.hpp"
#include "wrinkle/blendshape/viewer_html.hpp"
#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/render/renderer.hpp"
#include "wrinkle/track/fixed_lag.hpp"
#include "wrinkle/track/rgb_landmarks.hpp"
#include "wrinkle/track/tracker.hpp"
#include "wrinkle/wrinklemap/wrinkled_surface.hpp"

namespace {

using namespace wrinkle;

struct RunArgs {
    std::string rig = "builtin", source, out, landmarks = "auto";
    bool obj = false, preview = false, gltf = true, noFilter = false, realtime = false, wrinkledObj = false,
         smoothedWeights = TrackerOptions{}.smoothedDepthForWeights;
    long long maxFrames = -1;
    int lagFrames = 0;  // > 0: FixedLagSmoother (track/fixed_lag.hpp), frame t written at t + lagFrames
    // Defaults are the library's (TrackerOptions), so the CLI tracks like track_bench measures.
    int smoothingFrames = TrackerOptions{}.smoothing.frames, fitIterations = TrackerOptions{}.fitIterations,
        jointIterations = TrackerOptions{}.jointIterations, samples = TrackerOptions{}.samples;
    double upperBound = 1.0, smoothness = TrackerOptions{}.smoothness, sparsity = TrackerOptions{}.sparsity,
           sparsityCap = TrackerOptions{}.sparsityCap, landmarkWeight = 0.0,
           lidContour = TrackerOptions{}.lidContourWeight;
};

std::string csvHeader(const Rig& rig) {
    std::string h = "frame,timestamp,tx,ty,tz,qw,qx,qy,qz";
    for (const auto& n : rig.names) h += "," + n;
    return h + ",status";
}

// Prints the source's notes (once each) and its first problems on stdout as they
// appear (stderr stays for the one error line of a failed run).
class SourceReporter {
public:
    explicit SourceReporter(const FrameSource& s) : source_(s) {}
    void update(bool tty) {
        const SourceStats& st = source_.stats();
        for (; notes_ < st.notes.size(); ++notes_) line(tty, "note: " + st.notes[notes_]);
        for (; problems_ < st.problems.size() && problems_ < 5; ++problems_) line(tty, st.problems[problems_]);
        if (problems_ == 5 && st.problems.size() > 5 && !more_) {
            more_ = true;
            line(tty, "more frame problems are counted in the summary");
        }
    }

private:
    static void line(bool tty, const std::string& text) {
        if (tty) std::fprintf(stderr, "\r\033[K");  // clear the progress line
        std::cout << "face-track: " << text << std::endl;
    }
    const FrameSource& source_;
    size_t notes_ = 0, problems_ = 0;
    bool more_ = false;
};

int runCommand(const RunArgs& a) {
    const Rig rig = loadRigSpec(a.rig);
    TrackerOptions opt;
    opt.smoothing.frames = a.smoothingFrames;
    opt.smoothedDepthForWeights = a.smoothedWeights;
    opt.fitIterations = a.fitIterations;
    opt.jointIterations = a.jointIterations;
    opt.sparsity = a.sparsity;
    opt.sparsityCap = a.sparsityCap;
    opt.samples = a.samples;
    opt.upperBound = a.upperBound > 0 ? a.upperBound : std::numeric_limits<double>::infinity();
    opt.smoothness = a.smoothness;
    opt.lidContourWeight = a.lidContour;
    cli::RunLandmarks landmarks(a.landmarks, rig, a.rig == "builtin");
    opt.landmarkWeight = a.landmarkWeight;
    if (landmarks.mayHaveLandmarks()) useDlibLandmarkTerm(opt, a.landmarkWeight);  // weight 0.005 unless given
    opt.poseFilter.enabled = !a.noFilter;
    const bool obj = a.obj || a.wrinkledObj;
    const bool wantVertices = obj || a.preview;
    opt.reconstruct = wantVertices && a.lagFrames <= 0;  // with --lag the smoother rebuilds them from its weights
    Tracker tracker(rig, opt);
    FixedLagOptions lagOpt;
    lagOpt.lagFrames = std::max(0, a.lagFrames);
    FixedLagSmoother smoother(lagOpt, wantVertices ? &rig : nullptr);
    std::deque<Frame> held;  // --lag: the frames whose results are still held back
    const cli::RunWrinkles wrinkles = cli::loadRunWrinkles(a.rig, rig);  // the rig folder's wrinkle maps (issue 22)
    SourceOptions so;
    so.realtime = a.realtime;
    auto source = openSource(a.source, so);
    std::error_code ec;
    const bool outExisted = std::filesystem::exists(a.out, ec);
    ensureDirectory(a.out);
    const bool meshesExisted = std::filesystem::exists(a.out + "/meshes", ec),
               previewExisted = std::filesystem::exists(a.out + "/preview", ec);
    if (obj) ensureDirectory(a.out + "/meshes");
    if (a.preview) ensureDirectory(a.out + "/preview");
    auto removeOutputs = [&] {  // what this run created
        if (!outExisted) std::filesystem::remove_all(a.out, ec);
        if (outExisted && obj && !meshesExisted) std::filesystem::remove_all(a.out + "/meshes", ec);
        if (outExisted && a.preview && !previewExisted) std::filesystem::remove_all(a.out + "/preview", ec);
    };
    cli::installInterruptHandler();

    std::ostringstream csv;
    csv << csvHeader(rig) << "\n" << std::setprecision(9);
    RigAnimation anim;
    long long frames = 0, flagged = 0, withDepth = 0, lidColumns = 0;
    TrackTimings sum;
    const bool tty = cli::stdoutIsTerminal();
    const auto t0 = std::chrono::steady_clock::now();
    std::cout << "face-track: tracking " << source->describe() << " (Ctrl-C stops and keeps the frames tracked)"
              << std::endl;
    Frame f;
    SourceReporter reporter(*source);
    std::map<std::string, long long> flaggedBy;  // status -> frames
    auto say = [&](const std::string& text) {
        if (tty) std::fprintf(stderr, "\r\033[K");  // clear the progress line
        std::cout << "face-track: " << text << std::endl;
    };
    // One frame's outputs: its CSV row, animation key, mesh and preview (with --lag, lagFrames frames late).
    auto emit = [&](const Frame& f, const TrackResult& r) {
        const Eigen::Quaterniond q(r.pose.linear());
        const Eigen::Vector3d t = r.pose.translation();
        csv << f.index << "," << f.timestamp << "," << t.x() << "," << t.y() << "," << t.z() << "," << q.w() << ","
            << q.x() << "," << q.y() << "," << q.z();
        for (int i = 0; i < r.weights.size(); ++i) csv << "," << r.weights[i];
        csv << "," << trackStatusString(r.status) << "\n";
        if (anim.times.empty() || f.timestamp > anim.times.back()) {
            anim.times.push_back(f.timestamp);
            anim.weights.push_back(r.weights);
            anim.headPoses.push_back(r.pose);
        }
        char name[64];
        std::snprintf(name, sizeof name, "%06lld", f.index);
        if (obj) {
            FaceMesh m = rig.neutral;
            m.vertices = r.vertices;
            m.normals.resize(0, 3);
            writeMesh(a.out + "/meshes/" + name + ".obj", m);
            if (a.wrinkledObj && wrinkles.blender)  // the refined wrinkled surface of the frame (Eq. 3 on the maps)
                writeMesh(a.out + "/meshes/" + name + ".wrinkled.obj",
                          wrinkledSurface(rig.neutral, r.vertices,
                                          wrinkles.blender->blend(wrinkleMapWeights(rig, wrinkles.maps, r.weights))));
        }
        if (a.preview)
            writeImage(a.out + "/preview/" + name + ".png", cli::wrinkledPreview(f, rig, r, tracker.metresPerUnit(), wrinkles));
    };
    while ((a.maxFrames < 0 || frames < a.maxFrames) && !cli::interrupted() && source->next(f)) {
        landmarks.annotate(f, say);
        TrackResult r = tracker.track(f);
        ++frames;
        if (!r.tracked) ++flagged, ++flaggedBy[trackStatusString(r.status)];
        if (f.ok()) ++withDepth;
        lidColumns += r.lidColumns;
        reporter.update(tty);
        sum.total += r.timings.total;
        const std::string status = trackStatusString(r.status);
        if (lagOpt.lagFrames == 0) {
            emit(f, r);
        } else {
            Frame copy = f;  // the source may reuse f's buffers
            copy.rgb = f.rgb.clone(), copy.depth = f.depth.clone();
            held.push_back(std::move(copy));
            TrackResult out;
            if (smoother.push(std::move(r), out)) emit(held.front(), out), held.pop_front();
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (tty)
            std::fprintf(stderr, "\rframe %lld  %.1f fps (tracker %.2f ms/frame)  flagged %lld  %-24s", frames,
                         frames / std::max(1e-9, wall), sum.total / frames, flagged, status.c_str());
    }
    for (TrackResult out; !held.empty() && smoother.flush(out); held.pop_front()) emit(held.front(), out);
    if (tty) std::fprintf(stderr, "\n");
    reporter.update(false);
    std::string why;  // "no-face+held 20, no-depth+held 2"
    for (const auto& [status, n] : flaggedBy) why += (why.empty() ? "" : ", ") + status + " " + std::to_string(n);
    if (frames > 0 && withDepth == 0 && !cli::interrupted() && source->stats().endReason.empty()) {
        // Not one frame with usable depth (all missing or unreadable): a failed run, nothing is written.
        // (Frames with depth but no face are results: flagged in the CSV, the run succeeds.)
        removeOutputs();
        std::cout << "face-track: " << frames << " frames from " << source->describe() << ", " << flagged << " flagged ("
                  << why << "); source: " << source->stats().report() << std::endl;
        const auto& problems = source->stats().problems;
        throw InvalidInputError("no frame of " + a.source + " has usable depth (" + std::to_string(frames) + " of " +
                                std::to_string(frames) + " missing or unreadable)" +
                                (problems.empty() ? std::string() : "; first problem: " + problems.front()));
    }
    if (frames == 0) {
        removeOutputs();  // nothing was written into it
        if (cli::interrupted()) throw CancelledError("interrupted before the first frame");
        throw InvalidInputError("source '" + a.source + "' delivered no frames");
    }
    writeAtomically(a.out + "/tracking.csv", [&](const std::string& tmp) {
        std::ofstream o(tmp);
        o << csv.str();
        o.close();  // a full disk shows on close
        if (!o) throw IoError(fileMessage(a.out + "/tracking.csv", "write failed (disk full?)"));
    });
    std::string gltfNote;
    if (a.gltf && anim.times.size() >= 1) {
        GltfExportOptions go;
        if (!wrinkles.maps.empty()) go.wrinkleMaps = &wrinkles.maps;
        const auto g = exportGltf(a.out + "/animation.gltf", rig, go, &anim);
        gltfNote = ", " + g.report();
        // viewer.html beside tracking.csv: the animation with its wrinkles, self-contained.
        if (findThreeJs().empty()) gltfNote += "; no viewer.html: three.js not found (set WRINKLE_THREEJS)";
        else writeViewerHtml(a.out + "/viewer.html", a.out + "/animation.gltf"), gltfNote += "; wrote viewer.html";
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "face-track: " << frames << " frames from " << source->describe() << ", " << flagged << " flagged"
              << (why.empty() ? "" : " (" + why + ")") << ", tracker " << (frames ? sum.total / frames : 0.0)
              << " ms/frame, " << frames / std::max(1e-9, wall) << " fps overall; source: " << source->stats().report()
              << gltfNote << "; lid contours "
              << (opt.lidContourWeight > 0 ? std::to_string(frames ? lidColumns / frames : 0) + " columns per frame" : "off")
              << (landmarks.landmarker() ? "; " + landmarks.landmarker()->stats().report() : std::string()) << "\nwrote " << a.out
              << "/tracking.csv" << std::endl;
    if (cli::interrupted()) return kExitInterrupted;
    // A stream that ended early (a device gone, a recording cut short) fails the run; what was tracked is kept.
    if (!source->stats().endReason.empty())
        throw IoError(source->stats().endReason + " (the " + std::to_string(frames) + " frames before it are written)");
    return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
    return wrinkle::cli::runTool("face-track", [&] {
        CLI::App app{"face-track: real-time facial performance capture from RGB-D (Li et al. 2014, section 4.1)"};
        app.set_version_flag("--version", WRINKLE_VERSION_STRING);
        app.require_subcommand(1);
        RunArgs a;
        int exitCode = 0;
        auto* run = app.add_subcommand("run", "track a stream: per-frame weights + pose CSV, glTF animation, meshes");
        run->add_option("--rig", a.rig, "rig: builtin, ict[:DIR] (without ../shared: data/ict_face.wfm), a .wfm face model, a rig folder (manifest.json) or .gltf/.glb")
            ->capture_default_str();
        run->add_option("--source", a.source, "tum:DIR | images:DIR | oni:FILE | openni2[:URI] (openni2:Dummy = OpenNI2's test device)")
            ->required();
        run->add_flag("--realtime", a.realtime,
                      "oni:FILE: deliver frames at the recorded rate (default: as fast as the tracker runs; every frame either way)");
        run->add_option("--out", a.out, "output folder (tracking.csv, animation.gltf, viewer.html, meshes/, preview/)")->required();
        run->add_flag("--obj", a.obj, "write the tracked mesh E of every frame as meshes/NNNNNN.obj");
        run->add_flag("--preview", a.preview,
                      "write preview/NNNNNN.png: the input beside the tracked face (with the rig's wrinkle maps blended "
                      "by the frame's weights), 720 px tall");
        run->add_flag("--wrinkled-obj", a.wrinkledObj,
                      "with a rig that has wrinkle maps: also write meshes/NNNNNN.wrinkled.obj, the tracked mesh refined "
                      "and displaced by the frame's wrinkles (implies --obj)");
        run->add_flag("!--no-gltf", a.gltf, "do not write animation.gltf (nor viewer.html)");
        run->add_option("--frames", a.maxFrames, "stop after this many frames (-1 = all)");
        run->add_option("--smoothing-frames", a.smoothingFrames,
                        "k of the temporal depth average the rigid ICP reads (paper 4.1; 1 = none); the weight fit reads "
                        "the raw frame unless --smoothed-weights")
            ->capture_default_str();
        run->add_flag("--smoothed-weights", a.smoothedWeights,
                      "the weight fit reads the temporally averaged depth too (lags a moving face)");
        run->add_option("--joint-iterations", a.jointIterations,
                        "joint pose + weight Gauss-Newton rounds per frame (0 = alternate ICP and NNLS)")
            ->capture_default_str();
        run->add_option("--fit-iterations", a.fitIterations, "correspondence/NNLS rounds per pose (joint-iterations 0)")
            ->capture_default_str();
        run->add_option("--samples", a.samples, "rig vertices sampled for the weight fit")->capture_default_str();
        run->add_option("--upper-bound", a.upperBound, "weights <= this (0 = unbounded)")->capture_default_str();
        run->add_option("--smoothness", a.smoothness, "temporal weight smoothness (mm^2)")->capture_default_str();
        run->add_option("--sparsity", a.sparsity, "L1 prior on the weights (mm^2)")->capture_default_str();
        run->add_option("--sparsity-cap", a.sparsityCap,
                        "cap of each shape's L1 prior as a weight threshold (0 = none; frees lid and lip shapes)")
            ->capture_default_str();
        run->add_option("--landmark-weight", a.landmarkWeight,
                        "2D landmark term weight, px^2 vs mm^2 (needs frame landmarks; 0.1 measured best with 1 px landmarks; "
                        "0 with dlib's landmarks = 0.005)");
        run->add_option("--landmarks", a.landmarks,
                        "2D landmarks from each RGB frame in the weight and pose fit (paper 4.1): auto = dlib when "
                        "the frames have RGB, the rig has 68 landmark vertices, is not the procedural builtin face "
                        "and dlib's model is installed, else off with a message; dlib or dlib:MODEL = required; "
                        "none (or off) = depth alone. dlib's 68-point shape step on a tracked face box, about 1 ms "
                        "per frame")
            ->capture_default_str();
        run->add_option("--lag", a.lagFrames,
                        "fixed-lag smoothing of the weights: frame t is written when frame t + N is tracked, its weights "
                        "a centred average over +-N frames that keeps fast, large changes (N frames of latency, 33 ms "
                        "each at 30 fps; 0 = off; 2 measured: weight MAE 0.069 -> 0.064 on track_bench --real)")
            ->capture_default_str()
            ->check(CLI::NonNegativeNumber);
        run->add_option("--lid-contour", a.lidContour,
                        "weight of the lid-contour term (px^2 vs mm^2; 0 = off): where the rig's mesh has an opening "
                        "at each eye (ICT-FaceKit), the middle of each eye's depth hole, column by column, pulls the "
                        "middle of the model's opening (the lids' silhouettes), in the last joint round; the summary "
                        "says how many image columns measured the lids per frame")
            ->capture_default_str()
            ->check(CLI::NonNegativeNumber);
        run->add_flag("--no-pose-filter", a.noFilter, "output the raw ICP pose");
        run->callback([&] { exitCode = runCommand(a); });
        wrinkle::cli::addBuildRigCommand(app, exitCode);  // cmd_build_rig.cpp (issue 8)
        wrinkle::cli::addRecordCommand(app, exitCode);    // cmd_record.cpp (issue 20)
        wrinkle::cli::parse(app, argc, argv);
        return exitCode;
    });
}
