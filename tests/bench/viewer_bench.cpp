// The animation viewer's frame rate (issue 22): a 20-shape rig with 20 wrinkle maps
// (2048^2 textures) played at 960x720 in headless Chromium with software WebGL
// (SwiftShader), so a floor for any machine with a GPU. Baseline in the same run: the
// same page with the wrinkles off (no map blending in the shader).
//   viewer_bench [frames=30] [WxH=960x720]
// Rig: ICT-FaceKit's first 20 expressions when ../shared/data is there, else the
// built-in face (16 expressions + 4 copies). Needs chromium and three.js (npm).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>
#include <regex>

#include "test_support.hpp"
#include "web_support.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/viewer_html.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/ict_rig.hpp"
#include "wrinkle/wrinklemap/wrinkle_map.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
    const int frames = argc > 1 ? std::atoi(argv[1]) : 30;
    int W = 960, H = 720;
    if (argc > 2) std::sscanf(argv[2], "%dx%d", &W, &H);
    const std::string chromium = test::findProgram({"chromium", "chromium-browser", "google-chrome"});
    if (chromium.empty() || findThreeJs().empty()) {
        std::printf("viewer_bench: skipped (%s)\n", chromium.empty() ? "chromium not found" : "three.js not found");
        return 0;
    }
    Rig rig;
    std::string which;
    const std::string data = test::dataDir();
    if (!data.empty() && fs::is_directory(data + "/ict-facekit")) {
        rig = loadIctRig(data + "/ict-facekit");
        rig.names.resize(20);
        rig.deltas.resize(20);
        which = "ICT-FaceKit";
    } else {
        rig = builtinFace();
        for (int k = 0; k < 4; ++k) {
            rig.names.push_back(rig.names[k] + "_copy");
            rig.deltas.push_back(rig.deltas[k]);
        }
        which = "built-in face";
    }
    // 20 maps of 2048^2: furrow lines in one to three boxes inside the mesh's UV area.
    Eigen::Vector2d lo = rig.neutral.uvs.colwise().minCoeff(), hi = rig.neutral.uvs.colwise().maxCoeff();
    const int side = 2048;
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> U(0, 1);
    std::vector<WrinkleMap> maps;
    for (int k = 0; k < 20; ++k) {
        WrinkleMap m;
        m.name = rig.names[k];
        m.displacementMm = cv::Mat::zeros(side, side, CV_32F);
        m.mask = cv::Mat::zeros(side, side, CV_8U);
        for (int r = 0; r < 1 + k % 3; ++r) {
            const double u0 = lo.x() + (hi.x() - lo.x()) * 0.7 * U(rng), v0 = lo.y() + (hi.y() - lo.y()) * 0.8 * U(rng);
            const cv::Rect box(int(u0 * side), int((1 - v0) * side) - 200, 400, 200);
            cv::rectangle(m.mask, box, cv::Scalar(255), cv::FILLED);
            for (int l = 0; l < 8; ++l)
                cv::line(m.displacementMm, {box.x, box.y + 25 * l}, {box.x + box.width, box.y + 25 * l + 5}, cv::Scalar(-0.4), 3);
        }
        cv::GaussianBlur(m.displacementMm, m.displacementMm, cv::Size(0, 0), 1.5);
        m.mmPerTexel = measureMapPitch(rig.neutral, side).medianMm;
        maps.push_back(std::move(m));
    }
    RigAnimation anim;
    for (int f = 0; f < 60; ++f) {
        Eigen::VectorXd w(20);
        for (int k = 0; k < 20; ++k) w[k] = 0.5 + 0.5 * std::sin(0.2 * f + k);
        anim.times.push_back(f / 30.0);
        anim.weights.push_back(w);
    }
    const fs::path dir = fs::temp_directory_path() / ("wrinkle_viewer_bench_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    GltfExportOptions o;
    o.wrinkleMaps = &maps;
    const GltfExportResult g = exportGltf((dir / "animation.gltf").string(), rig, o, &anim);
    writeViewerHtml((dir / "viewer.html").string(), (dir / "animation.gltf").string());
    std::printf("viewer_bench: %s, %d shapes, %d glTF vertices, %d wrinkle maps %d^2, page %.1f MB; %d frames at %dx%d\n",
                which.c_str(), rig.numShapes(), g.vertices, g.wrinkleMaps, side,
                fs::file_size(dir / "viewer.html") / 1e6, frames, W, H);
    auto run = [&](bool wrinkles) {
        std::string out;
        test::runShell("timeout 580 " + test::chromiumCommand(chromium, W, H) + " --dump-dom 'file://" +
                           (dir / "viewer.html").string() + "?size=" + std::to_string(W) + "x" + std::to_string(H) +
                           "&bench=" + std::to_string(frames) + "&wrinkles=" + (wrinkles ? "1" : "0") + "'",
                       &out, false);
        std::smatch m;
        if (std::regex_search(out, m, std::regex("<title>bench ([0-9.]+) fps ([0-9.]+) ms/frame([^<]*)</title>")))
            return std::make_pair(std::stod(m[1]), std::string(m[3]));
        return std::make_pair(0.0, std::string("no result: ") + out.substr(0, 300));
    };
    const auto on = run(true), off = run(false);
    std::printf("  wrinkles on : %.1f fps (%.2f ms/frame)%s\n", on.first, on.first > 0 ? 1000 / on.first : 0, on.second.c_str());
    std::printf("  wrinkles off: %.1f fps (%.2f ms/frame) baseline, same page and run\n", off.first,
                off.first > 0 ? 1000 / off.first : 0);
    if (on.first > 0 && off.first > 0) std::printf("  ratio on / off: %.2f\n", on.first / off.first);
    fs::remove_all(dir);
    return 0;
}
