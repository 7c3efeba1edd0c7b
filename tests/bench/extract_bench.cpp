// Benchmark: exemplar extraction of the Lee Perry-Smith scan at 2048^2 (paper 3.1),
// displacement-map route, forehead + 2 crow's-feet crops x 6 rotations. Prints
// wall time per stage and the ratio to a baseline measured in the same run (the
// same extraction at 1024^2). Target: < 3 s on 2 cores. Skips without data.
#include <algorithm>
#include <vector>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "test_support.hpp"
#include "wrinkle/exemplar/exemplar_extract.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;
using Clock = std::chrono::steady_clock;

static double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int main(int argc, char** argv) {
    std::string data = test::dataDir();
    if (argc > 1) data = argv[1];
    const std::string d = data + "/leeperrysmith/";
    if (data.empty() || !std::filesystem::exists(d + "LeePerrySmith.obj")) {
        std::printf("extract_bench: skipped (no ../shared/data/leeperrysmith)\n");
        return 0;
    }
    const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
    auto t0 = Clock::now();
    ExemplarSource src;
    src.detail = readMesh(d + "LeePerrySmith.obj");
    src.texture = readColorImage(d + "Map-COL.jpg");
    src.displacement = cv::imread(d + "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg", cv::IMREAD_GRAYSCALE);
    const double tLoad = since(t0);
    ExemplarExtractOptions o;
    o.mmPerUnit = 900;
    o.displacement.scaleMm = 4.0;
    o.threads = threads;
    o.crops = {{"forehead", cv::Rect2d(0.40, 0.77, 0.20, 0.11), true},
               {"crowsfeet_left", cv::Rect2d(0.35, 0.65, 0.06, 0.08), true},
               {"crowsfeet_right", cv::Rect2d(0.60, 0.65, 0.06, 0.08), true}};
    auto run = [&](int res) {
        o.resolution = res;
        const auto t = Clock::now();
        const auto r = extractExemplars(src, o);
        const double s = since(t);
        std::printf("  %4d^2: %.3f s, %d exemplars\n", res, s, r.set.size());
        return s;
    };
    std::printf("extract_bench (Lee Perry-Smith, %d threads): input load %.3f s\n", threads, tLoad);
    const double base = run(1024);
    std::vector<double> t;
    for (int i = 0; i < 5; ++i) t.push_back(run(2048));
    std::sort(t.begin(), t.end());
    const double median = t[t.size() / 2];
    std::printf("extraction 2048^2: median of 5 %.3f s, best %.3f s (target < 3 s); ratio to 1024^2 baseline %.2fx; "
                "with load %.3f s\n",
                median, t.front(), median / base, median + tLoad);
    return 0;
}
