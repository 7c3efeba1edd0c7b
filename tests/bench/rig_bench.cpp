// Rig construction benchmark (issue 8): renders face-lab capture sets (5 head
// poses x 3 frames per expression, Kinect noise) of a known person, builds the
// rig, prints per-expression vertex errors against the true meshes (mm, face
// area without eyes and mouth interior) and the time per expression for fusion
// and for the fits. Then (--wrinkles: only this, --no-wrinkles: not) capture sets
// with the face lab's true wrinkles (closer, sharper camera) of the expressions that
// wrinkle, the rig built from them, and the wrinkle stage on each expression
// (blendshape/rig_wrinkles.hpp): its extra time per expression and the wrinkled
// shapes scored against the true wrinkle height. Not run by ctest.
//   rig_bench [--ict DIR | --builtin] [--expressions N] [--init neutral|template|both]
//             [--nonrigid] [--captures DIR (reuse / keep)] [--grid C R]
//             [--only NAME,...] [--dump DIR (per-vertex error CSVs + fitted weights)]
//             [--weights-reg X] (the expression weight fit's Tikhonov weight, for A/B runs)
//             [--no-refine] (no normal refinement of the expressions: build-rig --no-expression-refine)
//             [--refine-view-cos C] (the expression refinement's view gate, NormalRefineOptions::minViewCos; -1: none)
//             [--truth-scale S] (the person's expression deltas = S x the template's; use its own --captures)
//             [--wrinkles | --no-wrinkles] [--exemplars DIR]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>

#include "displace_fixtures.hpp"
#include "rig_fixtures.hpp"

using namespace wrinkle;

namespace {

struct Config {
    std::string label;
    ExpressionFitOptions expr;
    std::vector<std::string> only;  ///< build only these expressions (empty = all)
    std::string dump;               ///< folder for per-vertex error CSVs (empty = none)
};

// Per evaluation vertex of every shape: the true position, the built one (aligned
// like scoreRig) and the error, in mm, for looking at where a shape goes wrong.
void dumpErrors(const test::RigCase& c, const Rig& built, const std::string& dir) {
    std::filesystem::create_directories(dir);
    const double mm = millimetresPerUnit(c.truth.neutral.units);
    Eigen::MatrixX3d A(c.evalVertices.size(), 3), B(c.evalVertices.size(), 3);
    for (size_t i = 0; i < c.evalVertices.size(); ++i) {
        A.row(i) = built.neutral.vertices.row(c.evalVertices[i]);
        B.row(i) = c.truth.neutral.vertices.row(c.evalVertices[i]);
    }
    const Eigen::Isometry3d T = rigidAlign(A, B);
    for (int s = -1; s < built.numShapes(); ++s) {
        const std::string name = s < 0 ? "neutral" : built.names[s];
        const int k = s < 0 ? -1 : c.truth.find(name);
        if (s >= 0 && k < 0) continue;
        const Eigen::MatrixX3d b = s < 0 ? built.neutral.vertices : Eigen::MatrixX3d(built.neutral.vertices + built.deltas[s]);
        const Eigen::MatrixX3d t = k < 0 ? c.truth.neutral.vertices : Eigen::MatrixX3d(c.truth.neutral.vertices + c.truth.deltas[k]);
        std::FILE* f = std::fopen((dir + "/" + name + ".csv").c_str(), "w");
        if (!f) continue;
        std::fprintf(f, "vertex,tx,ty,tz,bx,by,bz,error\n");
        for (int v : c.evalVertices) {
            const Eigen::Vector3d bv = T * Eigen::Vector3d(b.row(v).transpose());
            const Eigen::Vector3d tv = t.row(v).transpose();
            std::fprintf(f, "%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", v, tv.x() * mm, tv.y() * mm, tv.z() * mm,
                         bv.x() * mm, bv.y() * mm, bv.z() * mm, (bv - tv).norm() * mm);
        }
        std::fclose(f);
    }
    std::printf("per-vertex errors written to %s/<shape>.csv\n", dir.c_str());
}

void run(const test::RigCase& c, const std::string& captures, const Config& cfg) {
    RigBuildOptions o;
    o.expression = cfg.expr;
    o.expressions = cfg.only;
    const auto t0 = std::chrono::steady_clock::now();
    const RigBuildResult r = buildRig(c.templ, captures, o);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto aligned = test::scoreRig(c, r.rig, true);
    const auto absolute = test::scoreRig(c, r.rig, false);
    std::printf("\n== %s (%s template, %d vertices, %zu evaluation vertices)\n", cfg.label.c_str(), c.templ.name.c_str(),
                c.templ.rig.numVertices(), c.evalVertices.size());
    std::printf("%-14s %9s %9s %9s %10s %8s %8s %6s\n", "shape", "mean mm", "95th mm", "max mm", "abs mean", "fuse s",
                "fit s", "scans");
    double worstMean = 0, worstP95 = 0, sumFuse = 0, sumFit = 0;
    int met = 0;
    for (size_t i = 0; i < aligned.size(); ++i) {
        const CaptureBuildReport* capp = &r.captures.front();
        for (const auto& cc : r.captures)
            if (cc.name == aligned[i].name) capp = &cc;
        const auto& cap = *capp;
        const auto& e = aligned[i].error;
        std::printf("%-14s %9.3f %9.3f %9.3f %10.3f %8.2f %8.2f %3d/%-3d\n", aligned[i].name.c_str(), e.meanMm, e.p95Mm,
                    e.maxMm, absolute[i].error.meanMm, cap.fusionSeconds, cap.fitSeconds, cap.framesUsed, cap.frames);
        worstMean = std::max(worstMean, e.meanMm);
        worstP95 = std::max(worstP95, e.p95Mm);
        sumFuse += cap.fusionSeconds;
        sumFit += cap.fitSeconds;
        met += e.meanMm <= 1.0 && e.p95Mm <= 2.5;
    }
    std::printf("%s: %d of %zu shapes meet mean <= 1.0 mm and 95th <= 2.5 mm; worst mean %.3f, worst 95th %.3f mm\n",
                cfg.label.c_str(), met, aligned.size(), worstMean, worstP95);
    std::printf("%s: time per capture: fusion %.2f s, fit %.2f s (mean); whole build %.1f s for %d expressions + neutral; "
                "%s\n",
                cfg.label.c_str(), sumFuse / aligned.size(), sumFit / aligned.size(), total, r.rig.numShapes(),
                r.neutralFit.report().c_str());
    for (const auto& s : r.skipped) std::printf("  skipped %s\n", s.c_str());
    if (!cfg.dump.empty()) {
        dumpErrors(c, r.rig, cfg.dump);
        // The largest template-delta weights each expression fit chose (relative to its start).
        for (size_t e = 0; e < r.expressionFits.size() && e < r.rig.names.size(); ++e) {
            const Eigen::VectorXd& w = r.expressionFits[e].templateWeights;
            std::vector<int> idx(static_cast<size_t>(w.size()));
            for (size_t k = 0; k < idx.size(); ++k) idx[k] = static_cast<int>(k);
            std::sort(idx.begin(), idx.end(), [&](int a, int b) { return std::abs(w[a]) > std::abs(w[b]); });
            std::printf("  weights %-12s", r.rig.names[e].c_str());
            for (size_t k = 0; k < idx.size() && k < 6; ++k)
                std::printf(" %s %+.2f", c.templ.rig.names[idx[k]].c_str(), w[idx[k]]);
            std::printf("\n");
        }
    }
}

constexpr double kWrinkleDistanceM = 0.55;  // wrinkled captures: 0.48 mm per pixel with wrinkledCaptureOptions()

// The wrinkle stage on a rig built from wrinkled captures: time per expression and scores.
void runWrinkles(const test::RigCase& c, const std::string& captures, const ExemplarSet& exemplars) {
    const CaptureOptions co = test::wrinkledCaptureOptions(c.truth);
    if (!std::filesystem::exists(captures + "/neutral/depth.txt")) {
        std::vector<std::string> names{"neutral"};
        names.insert(names.end(), c.truth.names.begin(), c.truth.names.end());
        ScanSetOptions scan;
        scan.distanceM = kWrinkleDistanceM;
        const auto t0 = std::chrono::steady_clock::now();
        writeScanSet(captures, c.truth, names, scan, co, 7);
        std::printf("rendered %zu wrinkled capture sets (%dx%d) to %s in %.1f s\n", names.size(), co.intrinsics.width,
                    co.intrinsics.height, captures.c_str(),
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    } else {
        std::printf("reusing wrinkled captures in %s\n", captures.c_str());
    }
    const RigBuildResult r = buildRig(c.templ, captures);
    RigWrinkleOptions wo;
    wo.synth.synth.threads = 2;
    const RigWrinkleResult w = synthesizeRigWrinkles(r, exemplars, wo);
    std::printf("\n== wrinkled expressions (%s template, %d vertices, %d exemplars)\n", c.templ.name.c_str(),
                r.rig.numVertices(), exemplars.size());
    std::printf("%-12s %8s %8s %10s %8s %9s %9s %8s %9s\n", "shape", "fuse s", "fit s", "wrinkle s", "regions",
                "refinedV", "rig disp", "corr", "out mm");
    double sumBuild = 0, sumWrinkle = 0;
    size_t s = 0;
    for (const auto& e : w.expressions) {
        const CaptureBuildReport* cap = &r.captures.front();
        for (const auto& cc : r.captures)
            if (cc.name == e.name) cap = &cc;
        sumBuild += cap->fusionSeconds + cap->fitSeconds;
        sumWrinkle += e.seconds;
        if (!e.ok) {
            std::printf("%-12s %8.2f %8.2f %10.2f FAILED: %s\n", e.name.c_str(), cap->fusionSeconds, cap->fitSeconds,
                        e.seconds, e.failure.c_str());
            continue;
        }
        const test::WrinkleScore sc = test::scoreWrinkledShape(c, r.rig, w, s++, co);
        std::printf("%-12s %8.2f %8.2f %10.2f %8d %9d %9d %8.3f %9.4f\n", e.name.c_str(), cap->fusionSeconds,
                    cap->fitSeconds, e.seconds, e.regions, e.refinedVertices, e.displacedRigVertices, sc.correlation,
                    sc.maxOutsideMm);
    }
    // The same frames with the true meshes and camera: what synthesis alone reaches,
    // without the registration's errors (a low figure here is detection / synthesis).
    std::vector<FrontalView> trueViews;
    for (const auto& name : c.truth.names) {
        const int k = r.rig.find(name);
        FrontalView v;
        if (k >= 0) v.rgb = r.views[k].rgb;
        v.camera.intrinsics = co.intrinsics;
        v.camera.worldToCamera = frontalHeadPose(c.truth, kWrinkleDistanceM);  // the frontal view (yaw 0, pitch 0)
        trueViews.push_back(v);
    }
    const RigWrinkleResult tw = synthesizeRigWrinkles(c.truth, trueViews, exemplars, wo);
    std::printf("with the true meshes and camera (synthesis alone):");
    for (size_t k = 0; k < tw.shapes.size(); ++k)
        std::printf(" %s %.3f", tw.shapes[k].name.c_str(), test::scoreWrinkledShape(c, c.truth, tw, k, co).correlation);
    std::printf("\n");
    const double n = std::max<size_t>(1, w.expressions.size());
    std::printf("wrinkles: time per capture for the wrinkle stage %.2f s extra (mean over %zu expressions) vs fusion + "
                "fit %.2f s (x%.2f); %s\n",
                sumWrinkle / n, w.expressions.size(), sumBuild / n, sumWrinkle / std::max(1e-9, sumBuild), w.report().c_str());
    std::printf("{\"bench\": \"rig_wrinkles\", \"template\": \"%s\", \"expressions\": %zu, \"secondsPerExpression\": %.3f, "
                "\"buildSecondsPerExpression\": %.3f, \"failed\": %d}\n",
                c.templ.name.c_str(), w.expressions.size(), sumWrinkle / n, sumBuild / n, w.failed());
}

}  // namespace

int main(int argc, char** argv) {
    std::string ict, captures, init = "both", exemplarDir, dump;
    std::vector<std::string> only;
    bool builtin = false, nonrigid = false, wrinkles = false, noWrinkles = false;
    double weightsReg = -1, truthScale = 1.0;
    bool noRefine = false;  // --no-refine: no normal refinement of the expressions (build-rig --no-expression-refine)
    double viewCos = -2;    // --refine-view-cos C: the expression refinement's view gate (NormalRefineOptions::minViewCos; -1 off)
    int expressions = 20, columns = 121, rows = 101;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--ict" && i + 1 < argc) ict = argv[++i];
        else if (a == "--builtin") builtin = true;
        else if (a == "--expressions" && i + 1 < argc) expressions = std::atoi(argv[++i]);
        else if (a == "--init" && i + 1 < argc) init = argv[++i];
        else if (a == "--nonrigid") nonrigid = true;
        else if (a == "--captures" && i + 1 < argc) captures = argv[++i];
        else if (a == "--wrinkles") wrinkles = true;
        else if (a == "--no-wrinkles") noWrinkles = true;
        else if (a == "--truth-scale" && i + 1 < argc) truthScale = std::atof(argv[++i]);
        else if (a == "--weights-reg" && i + 1 < argc) weightsReg = std::atof(argv[++i]);
        else if (a == "--no-refine") noRefine = true;
        else if (a == "--refine-view-cos" && i + 1 < argc) viewCos = std::atof(argv[++i]);
        else if (a == "--dump" && i + 1 < argc) dump = argv[++i];
        else if (a == "--only" && i + 1 < argc) {
            std::stringstream ss(argv[++i]);
            for (std::string n; std::getline(ss, n, ',');)
                if (!n.empty()) only.push_back(n);
        }
        else if (a == "--exemplars" && i + 1 < argc) exemplarDir = argv[++i];
        else if (a == "--grid" && i + 2 < argc) {
            columns = std::atoi(argv[++i]);
            rows = std::atoi(argv[++i]);
        } else {
            std::fprintf(stderr, "usage: rig_bench [--ict DIR | --builtin] [--expressions N] [--init neutral|template|both] "
                                 "[--nonrigid] [--captures DIR] [--grid C R] [--only a,b] [--dump DIR] [--weights-reg X] [--truth-scale S] "
                                 "[--no-refine] [--refine-view-cos C] "
                                 "[--wrinkles | --no-wrinkles] [--exemplars DIR]\n");
            return 2;
        }
    }
    if (ict.empty() && !builtin) {
        const auto d = std::filesystem::path(WRINKLE_SOURCE_DIR) / ".." / "shared" / "data" / "ict-facekit";
        if (std::filesystem::is_directory(d)) ict = d.string();
        else builtin = true;
    }
    std::vector<std::string> names;
    if (builtin) names = builtinExpressionNames();
    else
        for (const auto& r : paperExpressionRecipes()) names.push_back(r.name);
    if (static_cast<int>(names.size()) > expressions) names.resize(expressions);
    // The wrinkle section: the expressions the face lab's wrinkles follow
    // (facelab/wrinkle_field.hpp wrinkleActivation), their own wrinkled captures.
    // Default capture folders name the template, so a builtin run never reuses ICT captures.
    if (captures.empty())
        captures = (std::filesystem::temp_directory_path() / (builtin ? "rig_bench_captures_builtin" : "rig_bench_captures_ict"))
                       .string();
    const std::string wrinkleCaptures = captures + "_wrinkled";
    auto wrinkleSection = [&] {
        std::vector<std::string> wn;
        for (const std::string n : {"browRaiser", "browLower", "smile", "grin"})
            if (std::find(names.begin(), names.end(), n) != names.end()) wn.push_back(n);
        const test::RigCase wc = builtin ? test::builtinCase(columns, rows, wn) : test::ictCase(ict, wn);
        const ExemplarSet ex = exemplarDir.empty() ? test::skinPatchExemplars() : ExemplarSet::load(exemplarDir);
        runWrinkles(wc, wrinkleCaptures, ex);
    };
    if (wrinkles) {
        wrinkleSection();
        return 0;
    }
    test::RigCase c = builtin ? test::builtinCase(columns, rows, names) : test::ictCase(ict, names);
    // A person who expresses more or less strongly than the template (deltas scaled):
    // the expression fit must then move away from the template delta it starts from.
    for (auto& d : c.truth.deltas) d *= truthScale;
    if (!std::filesystem::exists(captures + "/neutral/depth.txt")) {
        const auto t0 = std::chrono::steady_clock::now();
        test::writeCaptures(c, captures);
        std::printf("rendered %zu capture sets to %s in %.1f s\n", names.size() + 1, captures.c_str(),
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    } else {
        std::printf("reusing captures in %s\n", captures.c_str());
    }
    if (init == "template" || init == "both") {
        Config cfg;
        cfg.label = "template-delta init + template weights + normal refinement";
        cfg.only = only;
        cfg.dump = dump;
        cfg.expr.init = ExpressionInit::TemplateDelta;
        cfg.expr.nonrigid = nonrigid;
        if (weightsReg >= 0) cfg.expr.weights.regularization = weightsReg;
        if (weightsReg >= 0) cfg.label += " (weights regularization " + std::to_string(weightsReg) + ")";
        if (nonrigid) cfg.label += " + cluster-rigid";
        if (noRefine) cfg.expr.refine = false, cfg.label += ", no normal refinement";
        if (viewCos > -2) cfg.expr.refinement.minViewCos = viewCos, cfg.label += ", view gate " + std::to_string(viewCos);
        run(c, captures, cfg);
    }
    if (init == "neutral" || init == "both") {
        Config cfg;
        cfg.label = "neutral init (paper: non-rigid warp of the neutral) + normal refinement";
        cfg.only = only;
        cfg.dump = dump.empty() ? dump : dump + "/neutral-init";
        cfg.expr.init = ExpressionInit::Neutral;
        cfg.expr.fitTemplateWeights = false;
        cfg.expr.nonrigid = true;
        if (viewCos > -2) cfg.expr.refinement.minViewCos = viewCos, cfg.label += ", view gate " + std::to_string(viewCos);
        run(c, captures, cfg);
    }
    if (!noWrinkles) wrinkleSection();
    return 0;
}
