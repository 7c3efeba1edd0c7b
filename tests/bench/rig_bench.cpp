// Rig construction benchmark (issue 8): renders face-lab capture sets (5 head
// poses x 3 frames per expression, Kinect noise) of a known person, builds the
// rig, prints per-expression vertex errors against the true meshes (mm, face
// area without eyes and mouth interior) and the time per expression for fusion
// and for the fits. Not run by ctest.
//   rig_bench [--ict DIR | --builtin] [--expressions N] [--init neutral|template|both]
//             [--nonrigid] [--captures DIR (reuse / keep)] [--grid C R]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "rig_fixtures.hpp"

using namespace wrinkle;

namespace {

struct Config {
    std::string label;
    ExpressionFitOptions expr;
};

void run(const test::RigCase& c, const std::string& captures, const Config& cfg) {
    RigBuildOptions o;
    o.expression = cfg.expr;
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
}

}  // namespace

int main(int argc, char** argv) {
    std::string ict, captures, init = "both";
    bool builtin = false, nonrigid = false;
    int expressions = 20, columns = 121, rows = 101;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--ict" && i + 1 < argc) ict = argv[++i];
        else if (a == "--builtin") builtin = true;
        else if (a == "--expressions" && i + 1 < argc) expressions = std::atoi(argv[++i]);
        else if (a == "--init" && i + 1 < argc) init = argv[++i];
        else if (a == "--nonrigid") nonrigid = true;
        else if (a == "--captures" && i + 1 < argc) captures = argv[++i];
        else if (a == "--grid" && i + 2 < argc) {
            columns = std::atoi(argv[++i]);
            rows = std::atoi(argv[++i]);
        } else {
            std::fprintf(stderr, "usage: rig_bench [--ict DIR | --builtin] [--expressions N] [--init neutral|template|both] "
                                 "[--nonrigid] [--captures DIR] [--grid C R]\n");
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
    const test::RigCase c = builtin ? test::builtinCase(columns, rows, names) : test::ictCase(ict, names);
    if (captures.empty()) captures = (std::filesystem::temp_directory_path() / "rig_bench_captures").string();
    if (!std::filesystem::exists(captures + "/neutral/depth.txt")) {
        const auto t0 = std::chrono::steady_clock::now();
        test::writeCaptures(c, captures);
        std::printf("rendered %zu capture sets to %s in %.1f s\n", names.size() + 1, captures.c_str(),
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    } else {
        std::printf("reusing captures in %s\n", captures.c_str());
    }
    if (init == "template" || init == "both") {
        Config cfg{"template-delta init + template weights + normal refinement", {}};
        cfg.expr.init = ExpressionInit::TemplateDelta;
        cfg.expr.nonrigid = nonrigid;
        if (nonrigid) cfg.label += " + cluster-rigid";
        run(c, captures, cfg);
    }
    if (init == "neutral" || init == "both") {
        Config cfg{"neutral init (paper: non-rigid warp of the neutral) + normal refinement", {}};
        cfg.expr.init = ExpressionInit::Neutral;
        cfg.expr.fitTemplateWeights = false;
        cfg.expr.nonrigid = true;
        run(c, captures, cfg);
    }
    return 0;
}
