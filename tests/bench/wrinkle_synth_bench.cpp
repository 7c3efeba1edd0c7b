// Benchmark of the whole wrinkle-synth stage (detect -> synthesize -> displace) on a
// 640x480 face-lab photo and a 10k-vertex built-in face mesh: per-stage times, the
// round-trip score, and ratios against baselines measured in the same run
// (exemplar light = no relighting; no refinement). Target: < 1 s total on 2 cores.
#include <algorithm>
#include <vector>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <iostream>

#include "displace_fixtures.hpp"

using namespace wrinkle;

namespace {

void line(const char* name, const WrinkleSynthResult& r, const test::RoundTripScore& s) {
    std::printf("%-28s total %.3f s | landmarks %.3f detect %.3f light %.3f synth %.3f displace %.3f "
                "(refine %.3f map %.3f smooth %.3f) | %d regions, %d -> %d vertices | corr %.3f, dist mean %.3f p95 %.3f mm, "
                "max outside %.4f mm\n",
                name, r.seconds, r.secondsLandmarks, r.secondsDetect, r.secondsLight, r.secondsSynth, r.secondsDisplace,
                r.displace.secondsRefine, r.displace.secondsMap, r.displace.secondsSmooth, int(r.detect.regions.size()),
                r.displace.inputVertices, r.displace.mesh.numVertices(), s.correlation, s.meanDistanceMm, s.p95DistanceMm,
                r.displace.maxOutsideMm);
}

}  // namespace

int main(int argc, char** argv) {
    const int repeats = argc > 1 ? std::atoi(argv[1]) : 3;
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
    WrinkleSynthOptions nr = test::faceLabOptions();
    nr.displace.refine = false;
    vs.push_back({"baseline: no refinement", nr});
    WrinkleSynthOptions ns = test::faceLabOptions();
    ns.displace.smoothing.iterations = 0;
    vs.push_back({"no smoothing", ns});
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
    return 0;
}
