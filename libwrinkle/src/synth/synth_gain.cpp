// Restoring the spread that EM's averaging loses (synthesize.hpp, SynthOptions::restoreSpread).
#include <algorithm>

#include "synth/detail_synthesizer.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

using namespace synth_detail;

double Synthesizer::Impl::spreadGain(const cv::Mat& H, const Level& f, const std::vector<cv::Mat>& g) {
    // Gain: the least-squares factor s making the exemplars' gradient operator applied
    // to s*H_s match the (contrast-normalized) input, over the mask. The operator is
    // known for relit sets (shade + Sobel) and height-gradient sets (Sobel); it
    // corrects the flattening of EM (FINDINGS: spread 0.75-0.95 of the truth).
    double gain = 1.0;
    cv::Mat& Hs = scratch[0];  // reused: fresh planes are page faults (sobelGradient's outputs are always fresh)
    for (int it = 0; it < (gradModel == kRelit ? 3 : 1); ++it) {
        cv::Mat sx, sy;
        H.convertTo(Hs, CV_32F, gain);
        if (gradModel == kRelit) sobelGradient(shadeHeight(Hs, exMm, preparedLight), sx, sy);
        else sobelGradient(Hs, sx, sy);
        double num = 0, den = 0;
        for (int y = 0; y < H.rows; ++y) {
            const uchar* m = f.mask.ptr<uchar>(y);
            const float *a = sx.ptr<float>(y), *b = sy.ptr<float>(y), *u = g[0].ptr<float>(y), *v = g[1].ptr<float>(y);
            for (int x = 0; x < H.cols; ++x)
                if (m[x]) {
                    num += double(a[x]) * f.contrast * u[x] + double(b[x]) * f.contrast * v[x];
                    den += double(a[x]) * a[x] + double(b[x]) * b[x];
                }
        }
        if (!(den > 0) || !(num > 0)) break;
        gain = std::clamp(gain * num / den, 1.0, 1.5);  // EM only flattens (0.7-0.95 of the truth)
    }
    return gain;
}

}  // namespace wrinkle
