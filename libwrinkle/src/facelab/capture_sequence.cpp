// Trajectories, TUM RGB-D folders and scan sets of synthetic captures.
#include "wrinkle/facelab/capture_sequence.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "render/detail_random.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle {

namespace {

double raisedCosine(double phase) { return 0.5 - 0.5 * std::cos(phase); }

Pose posed(const Rig& rig, const TrajectoryOptions& o, double yaw, double pitch, double roll, const Eigen::Vector3d& tMm) {
    Pose p = frontalHeadPose(rig, o.distanceM + 1e-3 * tMm.z(), yaw, pitch, roll);
    p.translation() += 1e-3 * Eigen::Vector3d(tMm.x(), tMm.y(), 0);
    return p;
}

void writeText(const std::string& path, const std::string& text) {
    writeAtomically(path, [&](const std::string& tmp) {
        std::ofstream f(tmp);
        f << text;
        if (!f) throw IoError(fileMessage(path, "cannot write"));
    });
}

std::string stamp(double t) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6f", t);
    return b;
}

}  // namespace

Trajectory makeTrajectory(const Rig& rig, const TrajectoryOptions& o) {
    if (o.frames < 1) throw InvalidInputError("makeTrajectory: frames must be >= 1");
    if (!(o.fps > 0) || !(o.periodSeconds > 0)) throw InvalidInputError("makeTrajectory: fps and periodSeconds must be > 0");
    if (!(o.distanceM > 0)) throw InvalidInputError("makeTrajectory: distanceM must be > 0");
    detail::Rng rng(o.seed);
    const int n = rig.numShapes();
    Trajectory tr;
    // Pose: independent slow sinusoids per degree of freedom.
    double period[6], phase[6];
    for (int k = 0; k < 6; ++k) {
        period[k] = o.periodSeconds * rng.uniform(1.5, 4.0);
        phase[k] = rng.uniform(0, 2 * M_PI);
    }
    std::vector<int> active;
    std::vector<double> wPeriod, wPhase;
    if (o.kind == TrajectoryKind::SmoothRandom && !o.shapes.empty()) {
        for (const auto& name : o.shapes) {
            const int k = rig.find(name);
            if (k < 0) throw InvalidInputError("makeTrajectory: the rig has no shape '" + name + "'");
            active.push_back(k);
            wPeriod.push_back(o.periodSeconds * rng.uniform(1.0, 2.5));
            wPhase.push_back(rng.uniform(0, 2 * M_PI));
        }
    } else if (o.kind == TrajectoryKind::SmoothRandom && n > 0) {
        std::vector<int> all(n);
        for (int i = 0; i < n; ++i) all[i] = i;
        for (int i = 0; i < std::min(o.activeShapes, n); ++i) {
            const int j = i + static_cast<int>(rng.uniform() * (n - i));
            std::swap(all[i], all[std::min(j, n - 1)]);
            active.push_back(all[i]);
            wPeriod.push_back(o.periodSeconds * rng.uniform(1.0, 2.5));
            wPhase.push_back(rng.uniform(0, 2 * M_PI));
        }
    }
    const int perShape = std::max(2, static_cast<int>(std::lround(o.periodSeconds * o.fps)));
    for (int i = 0; i < o.frames; ++i) {
        const double t = i / o.fps;
        tr.timestamps.push_back(o.startTime + t);
        Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
        if (o.kind == TrajectoryKind::SmoothRandom) {
            for (size_t a = 0; a < active.size(); ++a)
                w[active[a]] = o.maxWeight * raisedCosine(2 * M_PI * t / wPeriod[a] + wPhase[a]);
        } else if (n > 0) {
            const int k = (i / perShape) % n;
            const double ph = static_cast<double>(i % perShape) / (perShape - 1);
            w[k] = o.maxWeight * std::pow(std::sin(M_PI * ph), 2);
        }
        tr.weights.push_back(w);
        auto wave = [&](int k) { return std::sin(2 * M_PI * t / period[k] + phase[k]); };
        tr.headPoses.push_back(posed(rig, o, o.maxYawDeg * wave(0), o.maxPitchDeg * wave(1), o.maxRollDeg * wave(2),
                                     o.maxTranslationMm * Eigen::Vector3d(wave(3), wave(4), wave(5))));
    }
    return tr;
}

void writeTumSequence(const std::string& dir, const Rig& rig, const Trajectory& tr, const CaptureOptions& options,
                      std::uint64_t seed, const ProgressCallback& progress) {
    const size_t n = tr.timestamps.size();
    if (tr.weights.size() != n || tr.headPoses.size() != n)
        throw InvalidInputError("writeTumSequence: trajectory lists differ in length");
    ensureDirectory(dir + "/rgb");
    ensureDirectory(dir + "/depth");
    std::ostringstream rgbTxt, depthTxt, gt, wcsv, lmcsv;
    rgbTxt << "# color images (facelab synthetic capture)\n# timestamp filename\n";
    depthTxt << "# depth maps: 16-bit PNG, 5000 units per metre, 0 = invalid\n# timestamp filename\n";
    gt << "# ground truth HEAD pose in the fixed camera frame (x_camera = pose * x_head, metres)\n"
       << "# timestamp tx ty tz qx qy qz qw\n";
    wcsv << "timestamp";
    for (const auto& name : rig.names) wcsv << "," << name;
    wcsv << "\n";
    lmcsv << "timestamp";
    for (size_t k = 0; k < rig.landmarkVertices.size(); ++k) lmcsv << ",x" << k << ",y" << k << ",visible" << k;
    lmcsv << "\n";
    for (size_t i = 0; i < n; ++i) {
        const CaptureFrame fr = renderCapture(rig, tr.weights[i], tr.headPoses[i], options, seed + i);
        const std::string ts = stamp(tr.timestamps[i]);
        writeImage(dir + "/rgb/" + ts + ".png", fr.rgb);
        writeDepthPng(dir + "/depth/" + ts + ".png", fr.depth, 0.2);
        rgbTxt << ts << " rgb/" << ts << ".png\n";
        depthTxt << ts << " depth/" << ts << ".png\n";
        const Eigen::Quaterniond q(tr.headPoses[i].linear());
        const Eigen::Vector3d t = tr.headPoses[i].translation();
        gt << ts << std::setprecision(9) << " " << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y()
           << " " << q.z() << " " << q.w() << "\n";
        wcsv << ts;
        for (Eigen::Index k = 0; k < tr.weights[i].size(); ++k) wcsv << "," << std::setprecision(9) << tr.weights[i][k];
        wcsv << "\n";
        lmcsv << ts;
        for (size_t k = 0; k < fr.landmarks.size(); ++k)
            lmcsv << "," << std::setprecision(7) << fr.landmarks[k].x() << "," << fr.landmarks[k].y() << ","
                  << (fr.landmarkVisible[k] ? 1 : 0);
        lmcsv << "\n";
        reportProgress(progress, "rendering frames", static_cast<double>(i + 1) / n);
    }
    writeText(dir + "/rgb.txt", rgbTxt.str());
    writeText(dir + "/depth.txt", depthTxt.str());
    writeText(dir + "/groundtruth.txt", gt.str());
    writeText(dir + "/weights.csv", wcsv.str());
    writeText(dir + "/landmarks.csv", lmcsv.str());
    nlohmann::json j;
    j["intrinsics"] = toJson(options.intrinsics);
    j["depthUnitsPerMetre"] = 5000;
    j["frames"] = n;
    j["seed"] = seed;
    j["groundtruth"] = "head pose in the fixed camera frame: x_camera = pose * (metresPerUnit * x_rig)";
    j["rig"] = {{"units", rig.neutral.units}, {"vertices", rig.numVertices()}, {"shapes", rig.names},
                {"landmarkVertices", rig.landmarkVertices}};
    j["noise"] = {{"depth", options.depthNoise},
                  {"axialBaseMm", options.noise.axialBaseMm},
                  {"axialQuadraticMm", options.noise.axialQuadraticMm},
                  {"quantize", options.noise.quantize},
                  {"quantStepMmAt1m", options.noise.quantStepMmAt1m},
                  {"lateralSigmaPx", options.noise.lateralSigmaPx},
                  {"rgb", options.rgbNoise},
                  {"rgbSigma", options.rgb.sigma},
                  {"exposure", options.rgb.exposure}};
    j["provenance"] = provenance("facelab");
    writeJson(dir + "/capture.json", j);
    // What the TUM reader looks for (capture/frame_sources.hpp), so a capture with
    // another camera than the Kinect default reads back with its own intrinsics.
    writeJson(dir + "/intrinsics.json", toJson(options.intrinsics));
}

void writeScanSet(const std::string& dir, const Rig& rig, const std::vector<std::string>& expressions,
                  const ScanSetOptions& scan, const CaptureOptions& options, std::uint64_t seed,
                  const ProgressCallback& progress) {
    if (scan.yawsDeg.size() != scan.pitchesDeg.size() || scan.yawsDeg.empty())
        throw InvalidInputError("writeScanSet: yawsDeg and pitchesDeg must have the same, non-zero length");
    if (scan.framesPerView < 1) throw InvalidInputError("writeScanSet: framesPerView must be >= 1");
    for (const auto& name : expressions)
        if (name != "neutral" && rig.find(name) < 0)
            throw InvalidInputError("writeScanSet: the rig has no expression '" + name + "'");
    ensureDirectory(dir);
    for (size_t e = 0; e < expressions.size(); ++e) {
        Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.numShapes());
        if (expressions[e] != "neutral") w[rig.find(expressions[e])] = 1.0;
        Trajectory tr;
        int i = 0;
        for (size_t v = 0; v < scan.yawsDeg.size(); ++v)
            for (int f = 0; f < scan.framesPerView; ++f, ++i) {
                tr.timestamps.push_back(1.0 + i / 30.0);
                tr.weights.push_back(w);
                tr.headPoses.push_back(frontalHeadPose(rig, scan.distanceM, scan.yawsDeg[v], scan.pitchesDeg[v]));
            }
        ProgressCallback sub;
        if (progress)
            sub = [&](const std::string&, double f) {
                progress("scan " + expressions[e], (static_cast<double>(e) + f) / expressions.size());
            };
        writeTumSequence(dir + "/" + expressions[e], rig, tr, options, seed + 100000ULL * e, sub);
    }
}

}  // namespace wrinkle
