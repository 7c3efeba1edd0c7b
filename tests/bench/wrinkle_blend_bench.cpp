// Eq. 3 on wrinkle maps (issue 22): blending 20 wrinkle maps of 2048^2 for one
// frame on the CPU, target <= 20 ms. Baselines measured in the same run: the naive
// per-texel sum over every full map (blendWrinkleMapsNaive) and a dense vectorized
// sum (cv::scaleAdd over every full map).
//   wrinkle_blend_bench [side=2048] [maps=20] [repeats=15]
// Maps: each expression's wrinkles in 1-3 regions (forehead-, crow's-feet- and
// fold-sized boxes) holding furrow-like lines, as the offline stage makes them; plus
// the worst case where every map covers every texel.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>
#include <vector>

#include "wrinkle/wrinklemap/wrinkle_blend.hpp"

using namespace wrinkle;

namespace {

using Clock = std::chrono::steady_clock;

template <class F>
double medianMs(int repeats, F&& f) {
    std::vector<double> t;
    for (int i = 0; i < repeats; ++i) {
        const auto t0 = Clock::now();
        f();
        t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

std::vector<WrinkleMap> makeMaps(int side, int n, bool dense, std::mt19937& rng) {
    std::vector<WrinkleMap> maps;
    std::uniform_real_distribution<double> U(0, 1);
    for (int k = 0; k < n; ++k) {
        WrinkleMap m;
        m.name = "shape" + std::to_string(k);
        m.displacementMm = cv::Mat::zeros(side, side, CV_32F);
        m.mask = cv::Mat::zeros(side, side, CV_8U);
        if (dense) {
            cv::randu(m.displacementMm, -0.5, 0.2);
            m.mask.setTo(255);
        } else {
            const int regions = 1 + k % 3;
            for (int r = 0; r < regions; ++r) {
                // Region boxes 0.1-0.3 of the side wide, 0.05-0.15 high (forehead band to crow's feet).
                const int w = int(side * (0.1 + 0.2 * U(rng))), h = int(side * (0.05 + 0.1 * U(rng)));
                const int x = int((side - w) * U(rng)), y = int((side - h) * U(rng));
                cv::rectangle(m.mask, cv::Rect(x, y, w, h), cv::Scalar(255), cv::FILLED);
                for (int l = 0; l < 6; ++l) {
                    const int yy = y + int(h * U(rng));
                    cv::line(m.displacementMm, {x, yy}, {x + w - 1, yy + int(10 * (U(rng) - 0.5))}, cv::Scalar(-0.4),
                             3, cv::LINE_AA);
                }
            }
            cv::GaussianBlur(m.displacementMm, m.displacementMm, cv::Size(0, 0), 1.5);
        }
        maps.push_back(std::move(m));
    }
    return maps;
}

void run(const char* label, const std::vector<WrinkleMap>& maps, int repeats, int threads) {
    const int n = static_cast<int>(maps.size());
    Eigen::VectorXd w(n);
    for (int k = 0; k < n; ++k) w[k] = 0.05 + 0.9 * double(k) / std::max(1, n - 1);  // every weight non-zero
    WrinkleBlendOptions o;
    o.threads = threads;
    const auto tb = Clock::now();
    const WrinkleMapBlender b(maps, o);
    const double buildMs = std::chrono::duration<double, std::milli>(Clock::now() - tb).count();
    cv::Mat out;
    b.blend(w, out);  // warm
    const double fast = medianMs(repeats, [&] { b.blend(w, out); });
    // Dense baseline: the masked maps premultiplied once (not timed), then per frame one
    // vectorized multiply-add over every texel of every map (OpenCV).
    std::vector<cv::Mat> premult(n);
    for (int k = 0; k < n; ++k) {
        cv::Mat md;
        maps[k].mask.convertTo(md, CV_32F, 1.0 / 255.0);
        premult[k] = maps[k].displacementMm.mul(md);
    }
    cv::Mat dense(maps[0].displacementMm.size(), CV_32F);
    const double vec = medianMs(std::max(3, repeats / 3), [&] {
        dense.setTo(0);
        for (int k = 0; k < n; ++k) cv::scaleAdd(premult[k], w[k], dense, dense);
    });
    cv::Mat ref;
    const double naive = medianMs(1, [&] { ref = blendWrinkleMapsNaive(maps, w, true); });
    const double err = cv::norm(out, ref, cv::NORM_INF);
    std::printf("%-34s %2d maps %dx%d, stored %.1f %% of the tiles (setup %.0f ms): blend %.2f ms median of %d "
                "(%d threads) | naive per-texel %.1f ms -> %.0fx | dense vectorized (OpenCV scaleAdd) %.1f ms -> %.1fx | max diff %.2g mm | "
                "target 20 ms: %.2fx\n",
                label, n, maps[0].width(), maps[0].height(), 100.0 * b.storedShare(), buildMs, fast, repeats,
                threads > 0 ? threads : int(std::thread::hardware_concurrency()),
                naive, naive / fast, vec, vec / fast, err, fast / 20.0);
}

}  // namespace

int main(int argc, char** argv) {
    const int side = argc > 1 ? std::atoi(argv[1]) : 2048;
    const int n = argc > 2 ? std::atoi(argv[2]) : 20;
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 15;
    std::mt19937 rng(7);
    std::printf("wrinkle_blend_bench: Eq. 3 on wrinkle maps, D(t) = sum_i alpha_i M_i D_i, all %d weights non-zero\n", n);
    const auto sparse = makeMaps(side, n, false, rng);
    run("regions (as the offline stage)", sparse, repeats, 0);
    run("regions, one thread", sparse, repeats, 1);
    const auto dense = makeMaps(side, n, true, rng);
    run("worst case: every texel of every map", dense, std::max(3, repeats / 3), 0);
    return 0;
}
