// Benchmark of "depth that follows the photo" (pipeline/height_from_shading.hpp): face-lab
// renders of the ICT mean face (data/ict_face.wfm) with furrows 0.3-1.0 mm deep, the whole
// wrinkle-synth stage with the Lee Perry-Smith exemplars (data/exemplars_lps), synthesized
// vs true height inside the detected neighbourhood (image space): RMS ratio and correlation,
// with the height scale from shading (default) and without it (the exemplars' depth), same
// run. Issue 21 target: RMS within 0.8-1.25x of the truth, correlation >= 0.7.
// Usage: depth_scale_bench [CASES]
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/render/renderer.hpp"

using namespace wrinkle;

int main(int argc, char** argv) {
    const int cases = argc > 1 ? std::atoi(argv[1]) : 3;
    const FaceModel model = loadDefaultFaceModel();
    Rig rig = model.rig;
    rig.names.clear();
    rig.deltas.clear();
    const ExemplarSet lps = ExemplarSet::load(findDefaultData(kDefaultExemplarsDir));
    double sums[2][3] = {{0, 0, 0}, {0, 0, 0}};
    std::printf("case | scale from shading: RMS synth/true, corr | exemplar depth: RMS ratio, corr | true RMS mm\n");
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
        cam.worldToCamera = frontalHeadPose(rig, 0.55, c % 2 ? 12.0 : -8.0, 4.0);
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
        double figures[2][3];
        for (int k = 0; k < 2; ++k) {
            WrinkleSynthOptions o;
            o.synth.threads = 2;
            o.heightFromShading = k == 0;
            const WrinkleSynthResult r = runWrinkleSynth(in, o);
            const HeightComparison hc = compareHeights(r.heightMm, truth, r.detect.wrinkleMask);
            figures[k][0] = hc.synthRmsMm / std::max(1e-9, hc.trueRmsMm);
            figures[k][1] = hc.correlation;
            figures[k][2] = hc.trueRmsMm;
            for (int j = 0; j < 3; ++j) sums[k][j] += figures[k][j];
            if (k == 0)
                for (const auto& h : r.heightScales)
                    std::printf("    region %d,%d %dx%d: %s\n", h.box.x, h.box.y, h.box.width, h.box.height,
                                h.scale.report().c_str());
        }
        std::printf("%4d | %.2f, %.3f | %.2f, %.3f | %.3f\n", c, figures[0][0], figures[0][1], figures[1][0],
                    figures[1][1], figures[0][2]);
    }
    std::printf("\nmean of %d cases: scale from shading RMS ratio %.2f (target 0.8-1.25), corr %.3f (target >= 0.7); "
                "exemplar depth RMS ratio %.2f, corr %.3f\n",
                cases, sums[0][0] / cases, sums[0][1] / cases, sums[1][0] / cases, sums[1][1] / cases);
    return 0;
}
