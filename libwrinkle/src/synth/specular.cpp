// Highlights out of a skin photo: the dichromatic model per pixel (see specular.hpp).
#include "wrinkle/synth/specular.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "synth/detail_specular.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

std::string DiffuseImage::report() const {
    char b[160];
    std::snprintf(b, sizeof b, "highlights removed: skin colour (BGR, linear) %.2f %.2f %.2f, mean specular %.4f", skin[0],
                  skin[1], skin[2], meanSpecular);
    return b;
}

namespace {

// s at one pixel: least squares of I = d A + s W (unit A, W = w (1, 1, 1)), d, s >= 0, `a` the
// skin colour at the pixel, L its linear colour
double solveShare(const double* a, const double L[3], double w) {
    const double awl = w * (a[0] + a[1] + a[2]), dl = 1.0 - awl * awl;
    if (!(dl > 1e-6)) return 0.0;  // (a white skin colour here: nothing told apart)
    const double al = a[0] * L[0] + a[1] * L[1] + a[2] * L[2], wl = w * (L[0] + L[1] + L[2]);
    const double d = (al - awl * wl) / dl, s = (wl - awl * al) / dl;
    return d >= 0 ? std::max(0.0, s) : 0.0;  // (d < 0: outside the model, kept)
}

const double kWhite = 1.0 / std::sqrt(3.0);  // W's components

void checkPassOptions(const SpecularOptions& o) {
    if (!(o.gamma > 0) || !(o.smoothPx >= 0)) throw InvalidInputError("removeSpecular: gamma must be > 0, smoothPx >= 0");
}

}  // namespace

namespace detail {

SpecularPass specularFirstPass(const cv::Mat& bgr, const cv::Mat& mask, const SpecularOptions& o) {
    if (bgr.empty() || bgr.type() != CV_8UC3) throw InvalidInputError("removeSpecular: the photo must be 8-bit BGR");
    if (!mask.empty() && (mask.type() != CV_8U || mask.size() != bgr.size()))
        throw InvalidInputError("removeSpecular: the mask must be CV_8U of the photo's size");
    checkPassOptions(o);
    SpecularPass pass;
    pass.gamma = o.gamma;
    double* lut = pass.lut;
    for (int v = 0; v < 256; ++v) lut[v] = std::pow(v / 255.0, o.gamma);
    auto inMask = [&](int y, int x) { return mask.empty() || mask.at<uchar>(y, x) != 0; };
    // A: the per-channel median of the linear colour over the mask
    std::vector<double> ch[3];
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x)
            if (inMask(y, x)) {
                const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
                for (int c = 0; c < 3; ++c) ch[c].push_back(lut[p[c]]);
            }
    if (ch[0].size() < 16) throw InvalidInputError("removeSpecular: fewer than 16 mask pixels");
    double* A = pass.skin;
    for (int c = 0; c < 3; ++c) {
        std::nth_element(ch[c].begin(), ch[c].begin() + ch[c].size() / 2, ch[c].end());
        A[c] = ch[c][ch[c].size() / 2];
    }
    const double na = std::sqrt(A[0] * A[0] + A[1] * A[1] + A[2] * A[2]);
    if (!(na > 1e-9)) throw InvalidInputError("removeSpecular: the skin is black");
    for (int c = 0; c < 3; ++c) A[c] /= na;
    const double w = kWhite, aw = w * (A[0] + A[1] + A[2]), det = 1.0 - aw * aw;
    if (!(o.localSkinPx >= 0) || !std::isfinite(o.localSkinPx)) throw InvalidInputError("removeSpecular: localSkinPx must be >= 0");
    if (!(det > 1e-6)) throw InvalidInputError("removeSpecular: the skin colour is white (no chroma to tell highlights by)");
    pass.specular = cv::Mat(bgr.size(), CV_32F, cv::Scalar(0));
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x) {
            if (!inMask(y, x)) continue;
            const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
            const double L[3] = {lut[p[0]], lut[p[1]], lut[p[2]]};
            pass.specular.at<float>(y, x) = float(solveShare(A, L, w));
        }
    return pass;
}

DiffuseImage specularFinish(const SpecularPass& first, const cv::Mat& bgr, const cv::Mat& mask, const SpecularOptions& o) {
    checkPassOptions(o);
    if (!(o.localSkinPx >= 0) || !std::isfinite(o.localSkinPx)) throw InvalidInputError("removeSpecular: localSkinPx must be >= 0");
    if (o.gamma != first.gamma || first.specular.size() != bgr.size())
        throw InvalidInputError("removeSpecular: the first pass was made with another gamma or photo");
    const double* lut = first.lut;
    const double w = kWhite;
    auto inMask = [&](int y, int x) { return mask.empty() || mask.at<uchar>(y, x) != 0; };
    DiffuseImage out;
    for (int c = 0; c < 3; ++c) out.skin[c] = first.skin[c];
    out.specular = first.specular.clone();
    if (o.localSkinPx > 0) {
        // A per pixel: the first pass's diffuse colour (the photo minus s W, A global), Gaussian-weighted
        // over the mask (normalized convolution); then s again with it
        cv::Mat num(bgr.size(), CV_32FC3, cv::Scalar::all(0)), wt(bgr.size(), CV_32F, cv::Scalar(0));
        for (int y = 0; y < bgr.rows; ++y)
            for (int x = 0; x < bgr.cols; ++x) {
                if (!inMask(y, x)) continue;
                const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
                const double s = out.specular.at<float>(y, x);
                cv::Vec3f& q = num.at<cv::Vec3f>(y, x);
                for (int c = 0; c < 3; ++c) q[c] = float(std::max(0.0, lut[p[c]] - s * w));
                wt.at<float>(y, x) = 1.0f;
            }
        // (over the mask's box grown by the kernel's reach: outside the mask both are 0, so the crop's
        // replicated border is the same zeros the whole image would give; the image's own border as before)
        const int reach = int(std::ceil(4.0 * o.localSkinPx)) + 2;
        const cv::Rect mb = mask.empty() ? cv::Rect(0, 0, bgr.cols, bgr.rows) : cv::boundingRect(mask);
        const cv::Rect box =
            cv::Rect(mb.x - reach, mb.y - reach, mb.width + 2 * reach, mb.height + 2 * reach) & cv::Rect(0, 0, bgr.cols, bgr.rows);
        const cv::Mat numBox = num(box), wtBox = wt(box);
        cv::GaussianBlur(numBox, numBox, cv::Size(), o.localSkinPx, o.localSkinPx, cv::BORDER_REPLICATE);
        cv::GaussianBlur(wtBox, wtBox, cv::Size(), o.localSkinPx, o.localSkinPx, cv::BORDER_REPLICATE);
        for (int y = 0; y < bgr.rows; ++y)
            for (int x = 0; x < bgr.cols; ++x) {
                if (!inMask(y, x)) continue;
                const cv::Vec3f q = num.at<cv::Vec3f>(y, x);
                double a[3] = {q[0], q[1], q[2]};
                const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
                if (!(wt.at<float>(y, x) > 1e-6f) || !(n > 1e-9)) continue;
                for (double& v : a) v /= n;
                const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
                const double L[3] = {lut[p[0]], lut[p[1]], lut[p[2]]};
                out.specular.at<float>(y, x) = float(solveShare(a, L, w));
            }
    }
    if (o.smoothPx > 0) cv::GaussianBlur(out.specular, out.specular, cv::Size(), o.smoothPx, o.smoothPx, cv::BORDER_REPLICATE);
    out.bgr = bgr.clone();
    double sum = 0;
    long long n = 0;
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x) {
            if (!inMask(y, x)) {
                out.specular.at<float>(y, x) = 0;
                continue;
            }
            const double s = out.specular.at<float>(y, x);
            sum += s;
            ++n;
            const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
            cv::Vec3b& q = out.bgr.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c)
                q[c] = cv::saturate_cast<uchar>(255.0 * std::pow(std::max(0.0, lut[p[c]] - s * w), 1.0 / o.gamma));
        }
    out.meanSpecular = n ? sum / double(n) : 0.0;
    return out;
}


}  // namespace detail

DiffuseImage removeSpecular(const cv::Mat& bgr, const cv::Mat& mask, const SpecularOptions& o) {
    return detail::specularFinish(detail::specularFirstPass(bgr, mask, o), bgr, mask, o);
}

}  // namespace wrinkle
