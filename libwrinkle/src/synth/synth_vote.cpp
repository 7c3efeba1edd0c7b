// The E-step of the synthesizer (detail_synthesizer.hpp): matched height windows voted
// into the height image.
#include <cmath>

#include "synth/detail_synthesizer.hpp"

namespace wrinkle::synth_detail {

// Per output row Y and window row offset oy, every centre of row Y - oy adds its match's
// exemplar row segment (w contiguous heights) to the row's sums: contiguous loads, no
// per-tap lookups, and rows are independent (parallel without sharing).
cv::Mat vote(const PatchLibrary& lib, Level& L, bool robust, int threads) {
    TargetLevel& t = L.t;
    cv::Mat H(t.H, t.W, CV_32F, cv::Scalar(0));
    const int r = lib.r;
    std::vector<float> weight;
    if (robust) {
        weight.resize(L.dist.size());
        for (size_t j = 0; j < weight.size(); ++j) weight[j] = float(std::pow(double(L.dist[j]) + 1e-6, -0.6));
    }
    parallelFor(t.H, threads, [&](int Y) {
        thread_local std::vector<float> sum, wsum;
        sum.assign(size_t(t.W), 0.f);
        wsum.assign(size_t(t.W), 0.f);
        for (int oy = -r; oy <= r; ++oy) {
            const int cy = Y - oy;
            if (cy < 0 || cy >= t.H) continue;
            for (int j = t.rowStart[cy]; j < t.rowStart[cy + 1]; ++j) {
                const Match& m = L.nnf[j];
                const int cx = t.centres[j] - cy * t.W;
                const float wt = robust ? weight[size_t(j)] : 1.f;
                const float* src = lib.ex[m.e].h.ptr<float>(int(m.y) + oy) + (int(m.x) - r);
                float* s = sum.data() + (cx - r);
                float* c = wsum.data() + (cx - r);
                for (int k = 0; k < 2 * r + 1; ++k) {
                    s[k] += wt * src[k];
                    c[k] += wt;
                }
            }
        }
        float* row = H.ptr<float>(Y);
        int16_t* q = &t.q[size_t(Y) * t.W * kChannels + 2];
        for (int X = 0; X < t.W; ++X, q += kChannels) {
            row[X] = wsum[size_t(X)] > 0 ? sum[size_t(X)] / wsum[size_t(X)] : 0.f;
            *q = quantize(lib.sqrtLambda * row[X], lib.heightScale);
        }
    });
    return H;
}

void setHeight(const PatchLibrary& lib, TargetLevel& t, const cv::Mat& H) {
    for (int Y = 0; Y < t.H; ++Y)
        for (int X = 0; X < t.W; ++X)
            t.q[(size_t(Y) * t.W + X) * kChannels + 2] = quantize(lib.sqrtLambda * H.at<float>(Y, X), lib.heightScale);
}

}  // namespace wrinkle::synth_detail
