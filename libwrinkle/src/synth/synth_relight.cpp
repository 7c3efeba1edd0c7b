// Relit exemplar gradients (the light role of the synthesizer, detail_synthesizer.hpp):
// the normals' gradient planes once, then a new light is a pass over the texels.
#include <algorithm>
#include <cmath>

#include "detail_robust_spread.hpp"
#include "synth/detail_synthesizer.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/light.hpp"

namespace wrinkle {

using namespace synth_detail;
using detail::robustSpread;

void Synthesizer::Impl::buildNormalGradients() {
    normals.assign(set.exemplars.size(), {});
    normalGrad.assign(libs.size(), std::vector<cv::Mat>(set.exemplars.size()));
    parallelFor(int(set.exemplars.size()), opt.threads, [&](int e) {
        const Exemplar& ex = set.exemplars[size_t(e)];
        cv::Mat sx, sy;
        sobelGradient(ex.h, sx, sy);  // as shadeHeight: slopes = Sobel / pitch
        const double inv = 1.0 / ex.mmPerPixel;
        sx *= inv;
        sy *= inv;
        std::array<cv::Mat, 3>& n = normals[size_t(e)];
        cv::Mat len;
        cv::sqrt(sx.mul(sx) + sy.mul(sy) + 1.0, len);
        cv::divide(1.0, len, n[2]);
        n[0] = -sx.mul(n[2]);
        n[1] = -sy.mul(n[2]);
        std::vector<cv::Mat> g(6);  // d/dx, d/dy of each component
        for (int c = 0; c < 3; ++c) sobelGradient(n[c], g[2 * c], g[2 * c + 1]);
        for (size_t level = 0; level < libs.size(); ++level) {
            const double f = std::ldexp(1.0, -int(level)) * ex.mmPerPixel / exMm;
            std::vector<cv::Mat> gl(6);
            for (int c = 0; c < 6; ++c) gl[c] = toLevel(g[c], f, true);
            cv::merge(gl, normalGrad[level][size_t(e)]);  // CV_32FC(6), continuous
        }
    });
}

void Synthesizer::Impl::relight(const Light& light) {
    const auto t0 = Clock::now();
    const Eigen::Vector3d ld = light.direction.normalized();
    const float lx = float(ld.x()), ly = float(ld.y()), lz = float(ld.z()), s = float(1.0 - light.ambient);
    const int E = int(set.exemplars.size());
    // an exemplar with attached shadow (n . l <= 0 somewhere, the clamp of the shading model)
    // is relit the direct way, shadeHeight + Sobel + resampling: the same result, slower
    std::vector<std::array<cv::Mat, 2>> direct(static_cast<size_t>(E));
    parallelFor(E, opt.threads, [&](int e) {
        const std::array<cv::Mat, 3>& n = normals[size_t(e)];
        bool shadow = false;
        for (int y = 0; y < n[0].rows && !shadow; ++y) {
            const float *a = n[0].ptr<float>(y), *b = n[1].ptr<float>(y), *c = n[2].ptr<float>(y);
            for (int x = 0; x < n[0].cols; ++x)
                if (a[x] * lx + b[x] * ly + c[x] * lz <= 0.f) { shadow = true; break; }
        }
        if (shadow) {
            const Exemplar& ex = set.exemplars[size_t(e)];
            sobelGradient(shadeHeight(ex.h, ex.mmPerPixel, light), direct[size_t(e)][0], direct[size_t(e)][1]);
        }
    });
    for (size_t level = 0; level < libs.size(); ++level) {
        PatchLibrary& lib = libs[level];
        std::vector<std::vector<float>> samples(static_cast<size_t>(E));
        parallelFor(E, opt.threads, [&](int e) {
            ExemplarLevel& L = lib.ex[size_t(e)];
            const size_t n = size_t(L.W) * L.H;
            cv::Mat dgx, dgy;
            if (!direct[size_t(e)][0].empty()) {
                const Exemplar& ex = set.exemplars[size_t(e)];
                const double f = std::ldexp(1.0, -int(level)) * ex.mmPerPixel / exMm;
                dgx = toLevel(direct[size_t(e)][0], f, true);
                dgy = toLevel(direct[size_t(e)][1], f, true);
            }
            const float* g = normalGrad[level][size_t(e)].ptr<float>();
            const float cx = s * lx, cy = s * ly, cz = s * lz;
            float* d = L.data.data();
            const uint8_t* ok = L.texel.data();
            // texels outside the exemplar's mask keep the 0 that addExemplar wrote
            if (dgx.empty()) {
                for (size_t i = 0; i < n; ++i, d += kChannels, g += 6)
                    if (ok[i]) {
                        d[0] = cx * g[0] + cy * g[2] + cz * g[4];
                        d[1] = cx * g[1] + cy * g[3] + cz * g[5];
                    }
            } else {
                const float *a = dgx.ptr<float>(), *b = dgy.ptr<float>();  // continuous (fresh resize / Sobel output)
                for (size_t i = 0; i < n; ++i, d += kChannels)
                    if (ok[i]) { d[0] = a[i]; d[1] = b[i]; }
            }
            spreadSamples(L, samples[size_t(e)]);
        });
        std::vector<float> all;
        for (const auto& v : samples) all.insert(all.end(), v.begin(), v.end());
        lib.gradientSpread = robustSpread(std::move(all));
        quantizeLibrary(lib);
    }
    preparedLight = light;
    gradModel = kRelit;
    prepSeconds = since(t0);
}

}  // namespace wrinkle
