// Scale of the synthesized height from the photo's shading contrast.
#include "wrinkle/pipeline/height_from_shading.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <Eigen/Sparse>
#include <vector>
#include <opencv2/imgproc.hpp>

#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/line_directions.hpp"

namespace wrinkle {

namespace {

/// The map M from a height's pixel gradient to its gradient on the surface at (x, y)
/// (grad_s h = M grad_px h), from the camera-frame points (mm) of the depth's four
/// neighbours; false where one of them has no depth or the surface is degenerate.
/// (x, y) must be at least one pixel inside the image.
bool surfaceGradientMap(const cv::Mat& depthM, const Intrinsics& k, int x, int y, Eigen::Matrix<double, 3, 2>& M) {
    const float l = depthM.at<float>(y, x - 1), r = depthM.at<float>(y, x + 1);
    const float u = depthM.at<float>(y - 1, x), d = depthM.at<float>(y + 1, x);
    if (!(l > 0 && r > 0 && u > 0 && d > 0)) return false;
    auto point = [&](int px, int py, float depth) {
        const double z = 1000.0 * depth;
        return Eigen::Vector3d((px - k.cx) / k.fx * z, (py - k.cy) / k.fy * z, z);
    };
    Eigen::Matrix<double, 3, 2> J;
    J.col(0) = 0.5 * (point(x + 1, y, r) - point(x - 1, y, l));
    J.col(1) = 0.5 * (point(x, y + 1, d) - point(x, y - 1, u));
    const Eigen::Matrix2d G = J.transpose() * J;
    if (!(std::abs(G.determinant()) > 1e-12)) return false;
    M = J * G.inverse();
    return true;
}

/// The photo's shading ratio: `lum` over its low-pass (Gaussian, sigma `highPx`), after a
/// Gaussian of sigma `lowPx` (< 0.3: none). With `meshShading`, `lum` is first divided by the
/// unwrinkled Lambertian shading a + (1 - a) max(n . l, 0.05) of the mesh normals, so that the
/// low-pass is the albedo alone and the face's own curvature does not enter the ratio (pixels off
/// the mesh keep their luminance: replicated to the blur's reach).
cv::Mat photoShadingRatio(const cv::Mat& lum, const cv::Mat& normals, const Light& light, double highPx, double lowPx,
                          bool meshShading) {
    cv::Mat albedo;  // (a fresh buffer: a header of `lum` would overwrite the caller's image)
    if (meshShading) {
        albedo = lum.clone();
        const double a = std::clamp(light.ambient, 0.0, 0.95);
        const Eigen::Vector3d l = light.direction.normalized();
        for (int y = 0; y < lum.rows; ++y)
            for (int x = 0; x < lum.cols; ++x) {
                const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
                const Eigen::Vector3d n(nv[0], nv[1], nv[2]);
                if (!(n.norm() > 0.5)) continue;
                albedo.at<float>(y, x) = float(lum.at<float>(y, x) / (a + (1.0 - a) * std::max(0.05, n.normalized().dot(l))));
            }
    } else {
        albedo = lum;
    }
    cv::Mat low, band, q;
    cv::GaussianBlur(albedo, low, cv::Size(), highPx, highPx, cv::BORDER_REPLICATE);
    if (lowPx >= 0.3) cv::GaussianBlur(albedo, band, cv::Size(), lowPx, lowPx, cv::BORDER_REPLICATE);
    else band = albedo;
    q = cv::Mat(lum.size(), CV_32F, cv::Scalar(0));
    for (int y = 0; y < lum.rows; ++y)
        for (int x = 0; x < lum.cols; ++x) {
            const float lo = low.at<float>(y, x);
            q.at<float>(y, x) = lo > 1e-3f ? band.at<float>(y, x) / lo : 0.0f;  // 0: no ratio (dark or off the image)
        }
    return q;
}

}  // namespace

std::string ShadingScale::report() const {
    char b[300];
    char bound[80] = "";
    if (estimated && bounded)
        std::snprintf(bound, sizeof bound, " at its bound%s (the fit: %.2f; not a measurement)",
                      unbounded < scale ? " (minScale)" : depthBound ? " (maxDepthMm)" : " (maxScale)", unbounded);
    std::snprintf(b, sizeof b, "%s %.2f%s (photo contrast %.4f, predicted %.4f, corr %.2f, %d px)",
                  estimated ? "scale"
                  : shared  ? "no scale estimate, the other regions' median"
                            : "no scale estimate, kept",
                  scale, bound, photoContrast, heightContrast, correlation, pixels);
    return b;
}

ShadingScale heightScaleFromShading(const cv::Mat& image, const cv::Mat& heightMm, const cv::Mat& mask,
                                    const cv::Mat& depthM, const cv::Mat& normals, const Intrinsics& k,
                                    const Light& light, double mmPerPixel, const ShadingScaleOptions& o) {
    const cv::Size size = heightMm.size();
    if (heightMm.type() != CV_32F || mask.type() != CV_8U || depthM.type() != CV_32F || normals.type() != CV_32FC3 ||
        mask.size() != size || depthM.size() != size || normals.size() != size || image.size() != size)
        throw InvalidInputError("heightScaleFromShading: height CV_32F, mask CV_8U, depth CV_32F, normals CV_32FC3 and "
                                "the image must have one size");
    if (!(mmPerPixel > 0) || !(o.highPassMm > 0) || !(o.lowPassMm >= 0) || !(o.minScale > 0) || !(o.maxScale >= o.minScale) ||
        !(o.maxDepthMm >= 0))
        throw InvalidInputError("heightScaleFromShading: pitch, high-pass sigma and scale bounds must be > 0, maxDepthMm >= 0");
    ShadingScale out;
    const cv::Mat lum = image.type() == CV_32F ? image : luminance(image);
    const double sigma = std::max(0.5, o.highPassMm / mmPerPixel);
    const double a = std::clamp(light.ambient, 0.0, 0.95);
    const Eigen::Vector3d l = light.direction.normalized();

    // photo: relative contrast against its own low-pass
    const double fine = o.lowPassMm / mmPerPixel;
    const cv::Mat ratio = photoShadingRatio(lum, normals, light, sigma, fine, o.meshShading);
    // per pixel: the surface-gradient map M (grad_s h = M grad_px h), the unit normal, the height's pixel gradient
    struct Px {
        int x, y;
        Eigen::Matrix<double, 3, 2> M;
        Eigen::Vector3d n;
        Eigen::Vector2d hd;
        double base;  // the unwrinkled shading a + (1 - a) max(n . l, 0.05)
    };
    std::vector<Px> pxs;
    for (int y = 1; y + 1 < size.height; ++y)
        for (int x = 1; x + 1 < size.width; ++x) {
            if (!mask.at<uchar>(y, x)) continue;
            Eigen::Matrix<double, 3, 2> M;
            if (!surfaceGradientMap(depthM, k, x, y, M)) continue;
            const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
            Eigen::Vector3d nn(nv[0], nv[1], nv[2]);
            if (!(nn.norm() > 1e-6)) continue;
            nn.normalize();
            const Eigen::Vector2d hd(0.5 * (heightMm.at<float>(y, x + 1) - heightMm.at<float>(y, x - 1)),
                                     0.5 * (heightMm.at<float>(y + 1, x) - heightMm.at<float>(y - 1, x)));
            pxs.push_back({x, y, M, nn, hd, a + (1.0 - a) * std::max(0.05, nn.dot(l))});
        }
    // the pixels compared, and the photo's contrast p there
    std::vector<cv::Point> at;
    std::vector<double> p;
    for (int y = 1; y + 1 < size.height; ++y)
        for (int x = 1; x + 1 < size.width; ++x) {
            if (!mask.at<uchar>(y, x) || !(depthM.at<float>(y, x) > 0)) continue;
            const float r = ratio.at<float>(y, x);
            if (!(r > 0)) continue;
            at.emplace_back(x, y);
            p.push_back(r - 1.0);
        }
    // the band-passed relative shading change that the height times s predicts, at those pixels
    auto predict = [&](double s) {
        cv::Mat pred = cv::Mat::zeros(size, CV_32F);
        for (const Px& px : pxs) {
            const Eigen::Vector3d g = px.M * (s * px.hd);
            double v;
            if (o.nonlinear) {  // the tilted normal's Lambertian shading minus the untilted one's, relative
                // (0 at s = 0 also where the mesh faces away from the light)
                const Eigen::Vector3d t = px.n - g;
                v = (1.0 - a) * (std::max(0.0, t.dot(l) / t.norm()) - std::max(0.0, px.n.dot(l))) / px.base;
            } else {  // its first order in the gradient
                v = (1.0 - a) * -g.dot(l) / px.base;
            }
            pred.at<float>(px.y, px.x) = float(v);
        }
        cv::Mat predLow, predBand;
        cv::GaussianBlur(pred, predLow, cv::Size(), sigma, sigma, cv::BORDER_CONSTANT);
        if (fine >= 0.3) cv::GaussianBlur(pred, predBand, cv::Size(), fine, fine, cv::BORDER_CONSTANT);
        else predBand = pred;
        std::vector<double> q(at.size());
        for (size_t i = 0; i < at.size(); ++i) q[i] = predBand.at<float>(at[i]) - predLow.at<float>(at[i]);
        return q;
    };
    struct Moments {
        double vp = 0, vq = 0, cpq = 0;
    };
    auto moments = [&](const std::vector<double>& q) {
        double sp = 0, sq = 0, spp = 0, sqq = 0, spq = 0;
        const double n = double(p.size());
        for (size_t i = 0; i < p.size(); ++i) {
            sp += p[i]; sq += q[i]; spp += p[i] * p[i]; sqq += q[i] * q[i]; spq += p[i] * q[i];
        }
        Moments m;
        m.vp = std::max(0.0, spp / n - (sp / n) * (sp / n));
        m.vq = std::max(0.0, sqq / n - (sq / n) * (sq / n));
        m.cpq = spq / n - (sp / n) * (sq / n);
        return m;
    };
    const int n = int(p.size());
    out.pixels = n;
    if (n < std::max(2, o.minPixels)) return out;
    const Moments m1 = moments(predict(1.0));
    out.photoContrast = std::sqrt(m1.vp);
    out.heightContrast = std::sqrt(m1.vq);
    if (!(m1.vp > 0) || !(m1.vq > 0)) return out;
    out.correlation = m1.cpq / std::sqrt(m1.vp * m1.vq);
    if (!(out.correlation >= o.minCorrelation)) return out;
    // the scale whose predicted contrast matches the photo's: Std (equal standard deviations) or
    // Fit (least squares of the prediction against the photo); the closed forms when linear
    auto cost = [&](double s) {
        const Moments m = moments(predict(s));
        if (o.contrast == ShadingContrast::Std) return std::abs(std::log(std::sqrt(m.vq) / std::sqrt(m.vp)));
        return m.vq - 2.0 * m.cpq;  // mean (p - q)^2 minus the constant var(p)
    };
    // the upper bound: maxScale, and the scale that makes the region's deepest point maxDepthMm deep
    double deepest = 0;
    for (const Px& px : pxs) deepest = std::max(deepest, double(std::abs(heightMm.at<float>(px.y, px.x))));
    double upper = o.maxScale;
    if (o.maxDepthMm > 0 && deepest > 0) upper = std::max(o.minScale, std::min(upper, o.maxDepthMm / deepest));
    out.maxScale = upper;
    out.depthBound = upper < o.maxScale;
    double scale;
    if (!o.nonlinear) {
        scale = o.contrast == ShadingContrast::Std ? out.photoContrast / out.heightContrast : m1.cpq / m1.vq;
    } else {  // golden-section search over log s, after a coarse grid, in the bounds widened 4x each way
        // (so that a fit that runs into a bound is told from one that settles at it)
        const double lo = std::log(o.minScale / 4.0), hi = std::log(upper * 4.0);
        const int grid = 24;
        int best = 0;
        double bestCost = 1e300;
        for (int i = 0; i <= grid; ++i) {
            const double c = cost(std::exp(lo + (hi - lo) * i / grid));
            if (c < bestCost) {
                bestCost = c;
                best = i;
            }
        }
        double u = lo + (hi - lo) * std::max(0, best - 1) / grid, v = lo + (hi - lo) * std::min(grid, best + 1) / grid;
        const double r = 0.5 * (std::sqrt(5.0) - 1.0);
        double x1 = v - r * (v - u), x2 = u + r * (v - u), f1 = cost(std::exp(x1)), f2 = cost(std::exp(x2));
        for (int it = 0; it < 20; ++it) {
            if (f1 < f2) {
                v = x2; x2 = x1; f2 = f1; x1 = v - r * (v - u); f1 = cost(std::exp(x1));
            } else {
                u = x1; x1 = x2; f1 = f2; x2 = u + r * (v - u); f2 = cost(std::exp(x2));
            }
        }
        scale = std::exp(0.5 * (u + v));
    }
    out.unbounded = scale;
    out.scale = std::clamp(scale, o.minScale, upper);
    // beyond a bound by more than the search's resolution: the bound, not a measurement
    out.bounded = !(scale >= o.minScale * 0.995 && scale <= upper * 1.005);
    out.estimated = true;
    return out;
}

cv::Mat fitHeightToShading(const cv::Mat& image, const cv::Mat& heightMm, const cv::Mat& mask, const cv::Mat& depthM,
                           const cv::Mat& normals, const Intrinsics& k, const Light& light, double mmPerPixel,
                           const ShadingFitOptions& o, const cv::Mat& specular) {
    const cv::Size size = heightMm.size();
    if (!specular.empty() && (specular.type() != CV_32F || specular.size() != size))
        throw InvalidInputError("fitHeightToShading: the specular map must be CV_32F of the height's size");
    if (!(o.highlightSoftness >= 0)) throw InvalidInputError("fitHeightToShading: highlightSoftness must be >= 0");
    if (heightMm.type() != CV_32F || mask.type() != CV_8U || depthM.type() != CV_32F || normals.type() != CV_32FC3 ||
        mask.size() != size || depthM.size() != size || normals.size() != size || image.size() != size)
        throw InvalidInputError("fitHeightToShading: height CV_32F, mask CV_8U, depth CV_32F, normals CV_32FC3 and "
                                "the image must have one size");
    if (!(mmPerPixel > 0) || !(o.highPassMm > 0) || !(o.lowPassMm >= 0) || !(o.detailMm > 0) ||
        !(o.shadingWeight >= 0) || !(o.priorWeight > 0) || !(o.smoothWeight >= 0) || !(o.clampRange >= 0) || !(o.ridgeWeight >= 0) ||
        !(o.alongWeight >= 0) || !(o.alongSigmaMm > 0) || !(o.detailGain >= 0))
        throw InvalidInputError("fitHeightToShading: pitch, sigmas and the prior weight must be > 0, other weights >= 0");
    const cv::Mat lum = image.type() == CV_32F ? image : luminance(image);
    const double a = std::clamp(light.ambient, 0.0, 0.95);
    const Eigen::Vector3d l = light.direction.normalized();
    // the photo's band-passed shading ratio q
    const double hp = std::max(0.5, o.highPassMm / mmPerPixel), lp = o.lowPassMm / mmPerPixel;
    const cv::Mat ratioImage = photoShadingRatio(lum, normals, light, hp, lp, o.meshShading);
    // the synthesized height's coarse band L(H) (the prior and the boundary values)
    cv::Mat coarse;
    const double dm = o.detailMm / mmPerPixel;
    cv::GaussianBlur(heightMm, coarse, cv::Size(), dm, dm, cv::BORDER_REPLICATE);

    cv::Mat index(size, CV_32S, cv::Scalar(-1));
    int n = 0;
    for (int y = 1; y + 1 < size.height; ++y)
        for (int x = 1; x + 1 < size.width; ++x)
            if (mask.at<uchar>(y, x)) index.at<int>(y, x) = n++;
    if (n == 0) return heightMm.clone();

    // per pixel: the surface-gradient map M (grad_3d h = M grad_px h), the normal and the unwrinkled shading
    struct Px {
        Eigen::Matrix<double, 3, 2> M;
        Eigen::Vector3d n;
        double q;  // the photo over its low-pass: the shading ratio to explain
        double w;  // the shading residual's weight (highlightSoftness)
    };
    cv::Mat pxIndex(size, CV_32S, cv::Scalar(-1));
    std::vector<Px> pxs;
    if (o.shadingWeight > 0)
        for (int y = 1; y + 1 < size.height; ++y)
            for (int x = 1; x + 1 < size.width; ++x) {
                if (index.at<int>(y, x) < 0) continue;
                if (!(depthM.at<float>(y, x) > 0)) continue;
                const double q = ratioImage.at<float>(y, x);
                if (!(q > 0)) continue;
                Eigen::Matrix<double, 3, 2> M;
                if (!surfaceGradientMap(depthM, k, x, y, M)) continue;
                const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
                const Eigen::Vector3d nn = Eigen::Vector3d(nv[0], nv[1], nv[2]).normalized();
                if (!(nn.dot(l) > 0.05)) continue;
                double w = o.shadingWeight;
                if (!specular.empty() && o.highlightSoftness > 0) {
                    const double r = specular.at<float>(y, x) / o.highlightSoftness;
                    w /= 1.0 + r * r;
                }
                pxIndex.at<int>(y, x) = int(pxs.size());
                pxs.push_back({M, nn, q, w});
            }
    // Lambertian shading ratio of the tilted normal n - M hd to the untilted one
    auto ratio = [&](const Px& px, const Eigen::Vector2d& hd) {
        const Eigen::Vector3d t = px.n - px.M * hd;
        return (a + (1.0 - a) * std::max(0.0, t.dot(l) / t.norm())) / (a + (1.0 - a) * px.n.dot(l));
    };
    // the photo's local line direction (alongWeight): furrows run along it, their depth changes slowly there
    cv::Mat along;
    if (o.alongWeight > 0) {
        const double li = o.alongSigmaMm / mmPerPixel;
        along = lineDirections(ratioImage, std::max(0.0, 0.5 * li), std::max(0.5, li));
    }
    const double wa = o.alongWeight / (mmPerPixel * mmPerPixel);
    cv::Mat cur = coarse.clone();  // the current coarse height (fixed pixels keep L(H))
    const cv::Mat fine = (heightMm - coarse) * o.detailGain;  // the synthesized band kept (times detailGain)
    const double ws = o.smoothWeight / (mmPerPixel * mmPerPixel);
    Eigen::VectorXd h = Eigen::VectorXd::Zero(n);
    for (int step = 0; step < std::max(1, o.gaussNewtonSteps); ++step) {
        std::vector<Eigen::Triplet<double>> trip;
        std::vector<double> rhs;
        int row = 0;
        // one residual sqrt(w) (sum c_j h_j - b): fixed pixels move to the right-hand side
        auto addRow = [&](double w, std::initializer_list<std::pair<cv::Point, double>> terms, double b) {
            const double sw = std::sqrt(w);
            for (const auto& [pt, cf] : terms) {
                const int j = index.at<int>(pt);
                if (j >= 0) trip.emplace_back(row, j, sw * cf);
                else b -= cf * coarse.at<float>(pt);
            }
            rhs.push_back(sw * b);
            ++row;
        };
        for (int y = 1; y + 1 < size.height; ++y)
            for (int x = 1; x + 1 < size.width; ++x) {
                if (index.at<int>(y, x) < 0) continue;
                const cv::Point c(x, y);
                addRow(o.priorWeight, {{c, 1.0}}, coarse.at<float>(y, x));
                if (o.ridgeWeight > 0 && cur.at<float>(y, x) + fine.at<float>(y, x) > 0)
                    addRow(o.ridgeWeight, {{c, 1.0}}, -fine.at<float>(y, x));
                addRow(ws, {{cv::Point(x + 1, y), 1.0}, {c, -1.0}}, 0.0);
                addRow(ws, {{cv::Point(x, y + 1), 1.0}, {c, -1.0}}, 0.0);
                if (index.at<int>(y, x - 1) < 0) addRow(ws, {{c, 1.0}, {cv::Point(x - 1, y), -1.0}}, 0.0);
                if (index.at<int>(y - 1, x) < 0) addRow(ws, {{c, 1.0}, {cv::Point(x, y - 1), -1.0}}, 0.0);
                if (!along.empty()) {  // the whole height's derivative along the line: the kept fine band's too
                    const cv::Vec3f t = along.at<cv::Vec3f>(y, x);
                    if (t[2] > 0.01) {
                        const double tx = 0.5 * t[0], ty = 0.5 * t[1];
                        const double fineAlong = tx * (fine.at<float>(y, x + 1) - fine.at<float>(y, x - 1)) +
                                                 ty * (fine.at<float>(y + 1, x) - fine.at<float>(y - 1, x));
                        addRow(wa * t[2],
                               {{cv::Point(x + 1, y), tx}, {cv::Point(x - 1, y), -tx}, {cv::Point(x, y + 1), ty},
                                {cv::Point(x, y - 1), -ty}},
                               -fineAlong);
                    }
                }
                const int pi = pxIndex.at<int>(y, x);
                if (pi < 0) continue;
                const Px& px = pxs[size_t(pi)];
                // linearized at the current height: f(hd) ~ f0 + df . (hd - hd0)
                // (with shadeDetail the kept fine band's gradient tilts the normal too)
                const Eigen::Vector2d hd0(0.5 * (cur.at<float>(y, x + 1) - cur.at<float>(y, x - 1)),
                                          0.5 * (cur.at<float>(y + 1, x) - cur.at<float>(y - 1, x)));
                const Eigen::Vector2d hdF =
                    o.shadeDetail ? Eigen::Vector2d(0.5 * (fine.at<float>(y, x + 1) - fine.at<float>(y, x - 1)),
                                                    0.5 * (fine.at<float>(y + 1, x) - fine.at<float>(y - 1, x)))
                                  : Eigen::Vector2d::Zero();
                const double f0 = ratio(px, hd0 + hdF), e = 1e-4;
                const Eigen::Vector2d df((ratio(px, hd0 + hdF + Eigen::Vector2d(e, 0)) - f0) / e,
                                         (ratio(px, hd0 + hdF + Eigen::Vector2d(0, e)) - f0) / e);
                addRow(px.w,
                       {{cv::Point(x + 1, y), 0.5 * df.x()}, {cv::Point(x - 1, y), -0.5 * df.x()},
                        {cv::Point(x, y + 1), 0.5 * df.y()}, {cv::Point(x, y - 1), -0.5 * df.y()}},
                       px.q - f0 + df.dot(hd0));
            }
        Eigen::SparseMatrix<double> A(row, n);
        A.setFromTriplets(trip.begin(), trip.end());
        const Eigen::Map<const Eigen::VectorXd> b(rhs.data(), Eigen::Index(rhs.size()));
        const Eigen::SparseMatrix<double> N = A.transpose() * A;
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(N);
        if (solver.info() != Eigen::Success) throw InvalidInputError("fitHeightToShading: the normal equations do not factor");
        h = solver.solve(A.transpose() * b);
        for (int y = 1; y + 1 < size.height; ++y)
            for (int x = 1; x + 1 < size.width; ++x)
                if (const int j = index.at<int>(y, x); j >= 0) cur.at<float>(y, x) = float(h[j]);
    }
    // the input's range over the mask, times clampRange
    double lo = -1e30, hi = 1e30;
    if (o.clampRange > 0) {
        cv::minMaxLoc(heightMm, &lo, &hi, nullptr, nullptr, index >= 0);
        lo = std::min(0.0, lo) * o.clampRange;
        hi = std::max(0.0, hi) * o.clampRange;
    }
    cv::Mat out = heightMm.clone();
    for (int y = 1; y + 1 < size.height; ++y)
        for (int x = 1; x + 1 < size.width; ++x) {
            const int j = index.at<int>(y, x);
            if (j >= 0)
                out.at<float>(y, x) = float(std::clamp(h[j] + fine.at<float>(y, x), lo, hi));
        }
    return out;
}

}  // namespace wrinkle
