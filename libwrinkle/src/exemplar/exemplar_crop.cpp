#include "wrinkle/exemplar/exemplar_crop.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

namespace {
void checkPlanes(const ExemplarPlanes& p) {
    if (p.h.empty()) throw InvalidInputError("exemplar crop: empty height plane");
    const cv::Size s = p.h.size();
    if (p.h.type() != CV_32F || p.gx.size() != s || p.gy.size() != s || p.gx.type() != CV_32F ||
        p.gy.type() != CV_32F || p.mask.size() != s || p.mask.type() != CV_8U)
        throw InvalidInputError("exemplar crop: h, gx, gy must be CV_32F and mask CV_8U of one size");
    if (!p.texture.empty() && p.texture.size() != s)
        throw InvalidInputError("exemplar crop: texture size differs from the height plane");
}
}  // namespace

ExemplarPlanes cropAndRotate(const ExemplarPlanes& src, const cv::Rect2d& rect, const CropTransform& tf) {
    checkPlanes(src);
    if (!(rect.width >= 1 && rect.height >= 1)) throw InvalidInputError("exemplar crop: the rectangle is empty");
    const double px = tf.sourcePitchMm.x(), py = tf.sourcePitchMm.y();
    if (!(px > 0 && py > 0)) throw InvalidInputError("exemplar crop: the source pitch must be positive");
    const double target = tf.targetMmPerPixel > 0 ? tf.targetMmPerPixel : std::sqrt(px * py);
    const double th = tf.rotationDeg * M_PI / 180.0, c = std::cos(th), s = std::sin(th);
    Eigen::Matrix2d Rm;
    Rm << c, s, -s, c;  // destination offset = Rm * source offset (y down)
    const Eigen::Matrix2d D = Eigen::Vector2d(px, py).asDiagonal();
    // Source pixel offsets -> destination pixel offsets: A = Rm * D / target.
    const Eigen::Matrix2d A = Rm * D / target;
    const Eigen::Matrix2d Ainv = A.inverse();
    const double a = rect.width * px / target, b = rect.height * py / target;  // rect size in output pixels
    const int W = std::max(1, static_cast<int>(std::lround(std::abs(c) * a + std::abs(s) * b)));
    const int H = std::max(1, static_cast<int>(std::lround(std::abs(s) * a + std::abs(c) * b)));
    const Eigen::Vector2d cs(rect.x + (rect.width - 1) / 2.0, rect.y + (rect.height - 1) / 2.0);
    const Eigen::Vector2d cd((W - 1) / 2.0, (H - 1) / 2.0);
    cv::Mat map(H, W, CV_32FC2);
    cv::Mat inside(H, W, CV_8U, cv::Scalar(1));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const Eigen::Vector2d p = cs + Ainv * (Eigen::Vector2d(x, y) - cd);
            map.at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
            if (tf.clipToRect && (p.x() < rect.x - 1e-6 || p.y() < rect.y - 1e-6 || p.x() > rect.x + rect.width - 1 + 1e-6 ||
                                  p.y() > rect.y + rect.height - 1 + 1e-6))
                inside.at<uchar>(y, x) = 0;
        }
    // Only the source window the map reaches (+2 px for bilinear taps) is copied:
    // cloning the whole 2048^2 planes per crop and rotation dominated extraction.
    double mnx = 1e300, mny = 1e300, mxx = -1e300, mxy = -1e300;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const cv::Vec2f q = map.at<cv::Vec2f>(y, x);
            mnx = std::min(mnx, double(q[0]));
            mny = std::min(mny, double(q[1]));
            mxx = std::max(mxx, double(q[0]));
            mxy = std::max(mxy, double(q[1]));
        }
    const cv::Rect full(0, 0, src.h.cols, src.h.rows);
    cv::Rect roi = cv::Rect(cv::Point(int(std::floor(std::max(-1.0, mnx))) - 2, int(std::floor(std::max(-1.0, mny))) - 2),
                            cv::Point(int(std::ceil(std::min(double(full.width), mxx))) + 3,
                                      int(std::ceil(std::min(double(full.height), mxy))) + 3)) & full;
    if (roi.empty()) roi = cv::Rect(0, 0, 1, 1);  // the map lies outside: every sample is border (invalid)
    map -= cv::Scalar(roi.x, roi.y);
    ExemplarPlanes out;
    const cv::Mat srcMask = src.mask(roi);
    cv::Mat h0 = src.h(roi).clone();
    h0.setTo(0.0f, srcMask == 0);
    cv::patchNaNs(h0, 0.0);
    cv::Mat gx0 = src.gx(roi).clone(), gy0 = src.gy(roi).clone();
    gx0.setTo(0.0f, srcMask == 0);
    gy0.setTo(0.0f, srcMask == 0);
    cv::Mat m0, mOut;
    srcMask.convertTo(m0, CV_32F, 1.0 / 255.0);
    cv::remap(h0, out.h, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::Mat rgx, rgy;
    cv::remap(gx0, rgx, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(gy0, rgy, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(m0, mOut, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    // Gradient chain rule: g_dst = target * Rm * D^-1 * g_src = A^-T g_src.
    const Eigen::Matrix2d G = Ainv.transpose();
    out.gx = G(0, 0) * rgx + G(0, 1) * rgy;
    out.gy = G(1, 0) * rgx + G(1, 1) * rgy;
    out.mask = cv::Mat(H, W, CV_8U, cv::Scalar(0));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            if (inside.at<uchar>(y, x) && mOut.at<float>(y, x) > 0.999f) out.mask.at<uchar>(y, x) = 255;
    out.h.setTo(0.0f, out.mask == 0);
    out.gx.setTo(0.0f, out.mask == 0);
    out.gy.setTo(0.0f, out.mask == 0);
    if (!src.texture.empty())
        cv::remap(src.texture(roi), out.texture, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
    if (!out.texture.empty()) out.texture.setTo(cv::Scalar(0, 0, 0), out.mask == 0);
    return out;
}

Exemplar rotateExemplar(const Exemplar& ex, double deg) {
    ex.validate("rotateExemplar");
    ExemplarPlanes p{ex.h, ex.gx, ex.gy, ex.validMask(), cv::Mat()};
    CropTransform tf;
    tf.rotationDeg = deg;
    tf.sourcePitchMm = {ex.mmPerPixel, ex.mmPerPixel};
    tf.targetMmPerPixel = ex.mmPerPixel;
    const ExemplarPlanes r = cropAndRotate(p, cv::Rect2d(0, 0, ex.width(), ex.height()), tf);
    Exemplar out;
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "_r%03d", static_cast<int>(std::lround(deg)));
    out.name = ex.name + suffix;
    out.h = r.h;
    out.gx = r.gx;
    out.gy = r.gy;
    out.mask = r.mask;
    out.mmPerPixel = ex.mmPerPixel;
    out.rotationDeg = ex.rotationDeg + deg;
    out.meta = ex.meta;
    return out;
}

cv::Rect2d findWrinkleCrop(const cv::Mat& heightMm, const cv::Mat& mask, const cv::Size& size, double minValid) {
    if (heightMm.empty() || heightMm.type() != CV_32F || mask.size() != heightMm.size() || mask.type() != CV_8U)
        throw InvalidInputError("findWrinkleCrop: need CV_32F heights and a CV_8U mask of one size");
    if (size.width < 4 || size.height < 4 || size.width > heightMm.cols || size.height > heightMm.rows) return {};
    cv::Mat h = heightMm.clone();
    h.setTo(0.0f, mask == 0);
    cv::patchNaNs(h, 0.0);
    cv::Mat gx, gy;
    sobelGradient(h, gx, gy);
    cv::Mat valid;
    mask.convertTo(valid, CV_32F, 1.0 / 255.0);
    cv::erode(valid, valid, cv::Mat(), cv::Point(-1, -1), 2);  // drop gradients across the UV border
    cv::Mat jxx = gx.mul(gx).mul(valid), jxy = gx.mul(gy).mul(valid), jyy = gy.mul(gy).mul(valid);
    const double sigma = std::max(2.0, std::min(size.width, size.height) / 16.0);
    cv::GaussianBlur(jxx, jxx, cv::Size(), sigma);
    cv::GaussianBlur(jxy, jxy, cv::Size(), sigma);
    cv::GaussianBlur(jyy, jyy, cv::Size(), sigma);
    cv::Mat score(h.size(), CV_32F);
    for (int y = 0; y < h.rows; ++y)
        for (int x = 0; x < h.cols; ++x) {
            const float a = jxx.at<float>(y, x), b = jxy.at<float>(y, x), d = jyy.at<float>(y, x);
            const float tr = a + d;
            const float diff = std::sqrt((a - d) * (a - d) + 4 * b * b);
            const float coh = tr > 1e-20f ? diff / tr : 0.0f;
            score.at<float>(y, x) = tr * coh * coh;
        }
    cv::Mat is, iv;
    cv::integral(score, is, CV_64F);
    cv::Mat validFull;
    mask.convertTo(validFull, CV_32F, 1.0 / 255.0);
    cv::integral(validFull, iv, CV_64F);
    auto boxSum = [&](const cv::Mat& I, int x, int y) {
        return I.at<double>(y + size.height, x + size.width) - I.at<double>(y, x + size.width) -
               I.at<double>(y + size.height, x) + I.at<double>(y, x);
    };
    const int stride = std::max(1, std::min(size.width, size.height) / 8);
    double best = -1;
    cv::Rect2d bestRect;
    const double area = static_cast<double>(size.area());
    for (int y = 0; y + size.height <= h.rows; y += stride)
        for (int x = 0; x + size.width <= h.cols; x += stride) {
            if (boxSum(iv, x, y) < minValid * area) continue;
            const double sc = boxSum(is, x, y);
            if (sc > best) {
                best = sc;
                bestRect = cv::Rect2d(x, y, size.width, size.height);
            }
        }
    return best > 0 ? bestRect : cv::Rect2d();
}

cv::Rect2d foreheadCropFromLandmarks(const FaceMesh& mesh, const std::vector<int>& landmarks, int width, int height,
                                     double pitchYMm, double heightMm, double gapMm) {
    if (landmarks.size() < 27) throw InvalidInputError("forehead crop: need the 68 iBUG landmarks (brows are 17..26)");
    if (!mesh.hasUvs()) throw InvalidInputError("forehead crop: the mesh has no texture coordinates");
    if (!(pitchYMm > 0)) throw InvalidInputError("forehead crop: pitch must be positive");
    // First UV corner of every vertex.
    std::vector<int> uvOf(mesh.numVertices(), -1);
    for (int f = 0; f < mesh.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k)
            if (uvOf[mesh.triangles(f, k)] < 0) uvOf[mesh.triangles(f, k)] = mesh.uvTriangles(f, k);
    double x0 = 1e300, x1 = -1e300, yTop = 1e300;
    for (int l = 17; l <= 26; ++l) {
        const int v = landmarks[l];
        if (v < 0 || v >= mesh.numVertices() || uvOf[v] < 0)
            throw InvalidInputError("forehead crop: landmark " + std::to_string(l) + " is not a textured vertex");
        const Eigen::Vector2d t = uvToTexel(mesh.uvs.row(uvOf[v]).transpose(), width, height);
        x0 = std::min(x0, t.x());
        x1 = std::max(x1, t.x());
        yTop = std::min(yTop, t.y());
    }
    const double bottom = yTop - gapMm / pitchYMm, hPx = heightMm / pitchYMm;
    cv::Rect2d r(x0, bottom - hPx, x1 - x0, hPx);
    r &= cv::Rect2d(0, 0, width, height);
    return r;
}

}  // namespace wrinkle
