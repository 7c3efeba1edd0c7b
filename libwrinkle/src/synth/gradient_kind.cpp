// Declared gradient kinds (synth/gradient_kind.hpp).
#include "wrinkle/synth/gradient_kind.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

const char* toString(GradientKind kind) {
    switch (kind) {
        case GradientKind::Luminance: return "luminance";
        case GradientKind::HeightSobel: return "height-sobel";
        case GradientKind::HeightCentral: return "height-central";
        case GradientKind::SlopeCentral: return "slope-central";
        case GradientKind::Unknown: break;
    }
    return "unknown";
}

GradientKind parseGradientKind(const std::string& name, const std::string& what) {
    if (name == "luminance" || name == "photo") return GradientKind::Luminance;
    if (name == "height-sobel") return GradientKind::HeightSobel;
    if (name == "height-central") return GradientKind::HeightCentral;
    if (name == "slope-central") return GradientKind::SlopeCentral;
    throw InvalidInputError(what + ": gradient kind '" + name +
                            "' is not one of photo (= luminance), height-sobel, height-central, slope-central");
}

void heightGradient(const cv::Mat& h, GradientKind kind, cv::Mat& gx, cv::Mat& gy) {
    if (h.empty() || h.type() != CV_32FC1) throw InvalidInputError("heightGradient: need a non-empty CV_32F height image");
    if (kind == GradientKind::HeightSobel) {
        sobelGradient(h, gx, gy);
        return;
    }
    if (kind != GradientKind::HeightCentral)
        throw InvalidInputError("heightGradient: not a mm-per-pixel height gradient kind (height-sobel, height-central)");
    gx = cv::Mat(h.size(), CV_32F);
    gy = cv::Mat(h.size(), CV_32F);
    const int W = h.cols, H = h.rows;
    for (int y = 0; y < H; ++y) {
        const float* r = h.ptr<float>(y);
        const float* up = h.ptr<float>(std::max(0, y - 1));
        const float* dn = h.ptr<float>(std::min(H - 1, y + 1));
        const float sy = (y == 0 || y == H - 1) && H > 1 ? 1.f : 0.5f;
        float *a = gx.ptr<float>(y), *b = gy.ptr<float>(y);
        for (int x = 0; x < W; ++x) {
            const int x0 = std::max(0, x - 1), x1 = std::min(W - 1, x + 1);
            a[x] = x1 > x0 ? (r[x1] - r[x0]) / float(x1 - x0) : 0.f;
            b[x] = H > 1 ? (dn[x] - up[x]) * sy : 0.f;
        }
    }
}

cv::Mat sobelEquivalent(const cv::Mat& g, GradientKind kind, double mmPerPixel) {
    if (kind != GradientKind::HeightCentral && kind != GradientKind::SlopeCentral) return g;
    if (g.empty() || g.type() != CV_32FC2) throw InvalidInputError("sobelEquivalent: need a CV_32FC2 gradient");
    if (kind == GradientKind::SlopeCentral && !(mmPerPixel > 0 && std::isfinite(mmPerPixel)))
        throw InvalidInputError("sobelEquivalent: a slope-central gradient (mm per mm) needs the input's pitch in mm/px");
    cv::Mat p[2];
    cv::split(g, p);
    if (kind == GradientKind::SlopeCentral)
        for (cv::Mat& c : p) c *= mmPerPixel;  // mm per mm -> mm per pixel
    const cv::Mat k121 = (cv::Mat_<float>(3, 1) << 0.25f, 0.5f, 0.25f), one = (cv::Mat_<float>(1, 1) << 1.f);
    cv::sepFilter2D(p[0], p[0], CV_32F, one, k121, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);  // gx: smooth along y
    cv::sepFilter2D(p[1], p[1], CV_32F, k121.t(), one, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);  // gy: along x
    cv::Mat out;
    cv::merge(p, 2, out);
    return out;
}

}  // namespace wrinkle
