// Renderer benchmark: 640x480 renders of the built-in face at ~10k and ~96k
// triangles, with and without a UV height map, against a baseline measured in
// the same run (a 2-triangle full-screen quad: the per-pixel cost alone).
// Figures are process CPU time (std::clock), which a loaded shared machine
// inflates less than wall time. Not run by ctest. Usage: render_bench [repetitions]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <vector>

#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/render/kinect_noise.hpp"
#include "wrinkle/render/renderer.hpp"

using namespace wrinkle;

namespace {
template <class F>
double medianMs(int reps, F&& f) {
    std::vector<double> t;
    for (int i = 0; i < reps; ++i) {
        const std::clock_t c0 = std::clock();
        f();
        t.push_back(1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
    const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 15;
    // Baseline: a full-screen quad at 0.6 m (307,200 shaded pixels, 2 triangles).
    FaceMesh quad;
    quad.units = "m";
    quad.vertices.resize(4, 3);
    quad.vertices << -1, -1, 0.6, 1, -1, 0.6, 1, 1, 0.6, -1, 1, 0.6;
    quad.triangles.resize(2, 3);
    quad.triangles << 0, 1, 2, 0, 2, 3;
    const double base = medianMs(reps, [&] { render(quad, Camera{}); });

    FaceLabOptions small;
    small.columns = 72;
    small.rows = 72;  // 71 * 71 * 2 = 10,082 triangles
    const Rig faceSmall = builtinFace(small);
    const Rig faceFull = builtinFace();
    // Scale the face so it fills most of the frame at 0.6 m (as a close-up would).
    CaptureOptions co;
    co.depthNoise = co.rgbNoise = false;
    const Pose pose = frontalHeadPose(faceSmall, 0.35);
    Camera cam;
    cam.worldToCamera = pose;
    RenderOptions ro;
    ro.metresPerUnit = 0.001;
    int covered = 0;
    const double tSmall = medianMs(reps, [&] { covered = render(faceSmall.neutral, cam, ro).coveredPixels; });
    const double tFull = medianMs(reps, [&] { render(faceFull.neutral, cam, ro); });
    WrinkleFieldOptions wo;
    wo.size = 1024;
    const WrinkleField wf = generateWrinkleField(faceFull.neutral, faceFull.landmarkVertices, wo);
    RenderOptions rh = ro;
    rh.heightMap = wf.heightMm;
    const double tHeight = medianMs(reps, [&] { render(faceFull.neutral, cam, rh); });
    const RenderResult r = render(faceFull.neutral, cam, ro);
    const double tNoise = medianMs(reps, [&] { applyKinectNoise(r.depth, r.normals, cam.intrinsics, {}, 1); });
    const double tCapture = medianMs(reps, [&] {
        renderCapture(faceFull, Eigen::VectorXd::Zero(faceFull.numShapes()), frontalHeadPose(faceFull, 0.7), CaptureOptions{}, 1);
    });

    std::printf("render_bench (640x480, one thread, CPU ms, median of %d)\n", reps);
    std::printf("  baseline full-screen quad (307200 px, 2 tris):   %7.2f ms\n", base);
    std::printf("  built-in face, %6d tris, %6d px covered:     %7.2f ms  (x%.2f baseline)\n", faceSmall.neutral.numTriangles(),
                covered, tSmall, tSmall / base);
    std::printf("  built-in face, %6d tris:                       %7.2f ms  (x%.2f baseline)\n", faceFull.neutral.numTriangles(),
                tFull, tFull / base);
    std::printf("  same + 1024^2 wrinkle height map (bump):        %7.2f ms  (x%.2f baseline)\n", tHeight, tHeight / base);
    std::printf("  Kinect noise on that depth:                     %7.2f ms\n", tNoise);
    std::printf("  renderCapture (face at 0.7 m, noise + rgb):     %7.2f ms\n", tCapture);
    std::printf("  target: 10k triangles well under 50 ms -> %s\n", tSmall < 50 ? "met" : "NOT met");
    return 0;
}
