// Light estimation and relit exemplars (see synth/light.hpp).
#include "wrinkle/synth/light.hpp"
#include "detail_robust_spread.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/error.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/synthesize.hpp"

namespace wrinkle {

Light lightFromAngles(double azimuthDeg, double elevationDeg, double ambient) {
    const double az = azimuthDeg * CV_PI / 180.0, el = elevationDeg * CV_PI / 180.0;
    Light l;
    l.direction = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    l.ambient = ambient;
    return l;
}

std::string LightEstimate::report() const {
    std::ostringstream s;
    s.precision(3);
    const Eigen::Vector3d& d = light.direction;
    s << "light (" << method << "): azimuth " << std::atan2(d.y(), d.x()) * 180 / CV_PI << " deg, elevation "
      << std::asin(std::clamp(d.z(), -1.0, 1.0)) * 180 / CV_PI << " deg, ambient " << light.ambient << ", residual "
      << residual << " over " << samples;
    return s.str();
}

cv::Mat shadeHeight(const cv::Mat& heightMm, double mmPerPixel, const Light& light) {
    if (heightMm.empty() || heightMm.type() != CV_32FC1) throw InvalidInputError("shadeHeight: need a CV_32F height image");
    if (!(mmPerPixel > 0)) throw InvalidInputError("shadeHeight: mmPerPixel must be > 0");
    const Eigen::Vector3d l = light.direction.normalized();
    cv::Mat gx, gy, out(heightMm.size(), CV_32F);
    sobelGradient(heightMm, gx, gy);
    const float inv = float(1.0 / mmPerPixel), amb = float(light.ambient);
    for (int y = 0; y < out.rows; ++y)
        for (int x = 0; x < out.cols; ++x) {
            const float sx = gx.at<float>(y, x) * inv, sy = gy.at<float>(y, x) * inv;
            const float d = (-sx * float(l.x()) - sy * float(l.y()) + float(l.z())) / std::sqrt(sx * sx + sy * sy + 1.f);
            out.at<float>(y, x) = amb + (1.f - amb) * std::max(0.f, d);
        }
    return out;
}

Exemplar relightExemplar(const Exemplar& e, const Light& light) {
    Exemplar r = e;
    sobelGradient(shadeHeight(e.h, e.mmPerPixel, light), r.gx, r.gy);
    r.name = e.name + "_relit";
    r.meta["relit"] = {{"direction", {light.direction.x(), light.direction.y(), light.direction.z()}},
                       {"ambient", light.ambient}};
    return r;
}

ExemplarSet relightExemplarSet(const ExemplarSet& set, const Light& light) {
    ExemplarSet out;
    out.lambdaHint = set.lambdaHint;
    out.meta = set.meta;
    for (const Exemplar& e : set.exemplars) out.exemplars.push_back(relightExemplar(e, light));
    return out;
}

namespace {

/// Least squares of I = c0 + c1 max(0, n . l) with c0, c1 >= 0 over the samples; the RMS residual.
double clampedLambertFit(const std::vector<Eigen::Vector3d>& ns, const std::vector<double>& is, const Eigen::Vector3d& l,
                         double& c0, double& c1) {
    double sx = 0, sxx = 0, si = 0, sxi = 0, sii = 0;
    const double n = double(ns.size());
    for (size_t i = 0; i < ns.size(); ++i) {
        const double x = std::max(0.0, ns[i].dot(l));
        sx += x; sxx += x * x; si += is[i]; sxi += x * is[i]; sii += is[i] * is[i];
    }
    const double det = n * sxx - sx * sx;
    c1 = det > 1e-12 ? (n * sxi - sx * si) / det : 0.0;
    c0 = (si - c1 * sx) / n;
    if (c1 < 0) { c1 = 0; c0 = si / n; }
    if (c0 < 0) { c0 = 0; c1 = sxx > 1e-12 ? std::max(0.0, sxi / sxx) : 0.0; }
    const double se = sii - 2 * c0 * si - 2 * c1 * sxi + c0 * c0 * n + 2 * c0 * c1 * sx + c1 * c1 * sxx;
    return std::sqrt(std::max(0.0, se) / n);
}

}  // namespace

LightEstimate estimateLightFromNormals(const cv::Mat& normals, const cv::Mat& image, const cv::Mat& mask) {
    if (normals.empty() || normals.type() != CV_32FC3) throw InvalidInputError("estimateLightFromNormals: normals must be CV_32FC3");
    if (image.size() != normals.size()) throw InvalidInputError("estimateLightFromNormals: image and normals differ in size");
    if (!mask.empty() && (mask.size() != normals.size() || mask.type() != CV_8UC1))
        throw InvalidInputError("estimateLightFromNormals: mask must be CV_8U of the normals' size");
    cv::Mat lum;
    if (image.type() == CV_32FC1) lum = image;
    else {
        cv::Mat f;
        image.convertTo(f, CV_32F, image.depth() == CV_8U ? 1.0 / 255.0 : 1.0);
        if (f.channels() == 3) cv::cvtColor(f, lum, cv::COLOR_BGR2GRAY);
        else if (f.channels() == 1) lum = f;
        else throw InvalidInputError("estimateLightFromNormals: image must have 1 or 3 channels");
    }
    // The usable pixels (inside the mask, finite, a normal of about unit length), read once for
    // the linear passes and the clamped search below.
    std::vector<Eigen::Vector3d> raw;  // the normal as stored
    std::vector<double> is;            // the pixel's luminance
    for (int y = 0; y < lum.rows; ++y)
        for (int x = 0; x < lum.cols; ++x) {
            if (!mask.empty() && !mask.at<uchar>(y, x)) continue;
            const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
            const float I = lum.at<float>(y, x);
            if (!std::isfinite(I) || !std::isfinite(nv[0]) || cv::norm(nv) < 0.5) continue;
            raw.emplace_back(nv[0], nv[1], nv[2]);
            is.push_back(I);
        }
    Eigen::Vector4d c = Eigen::Vector4d::Zero();
    LightEstimate est;
    est.method = "normals";
    bool linearLit = true;
    for (int pass = 0; pass < 3; ++pass) {
        Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
        Eigen::Vector4d b = Eigen::Vector4d::Zero();
        long long n = 0;
        for (size_t k = 0; k < raw.size(); ++k) {
            const Eigen::Vector4d a(1.0, raw[k].x(), raw[k].y(), raw[k].z());
            if (pass > 0 && c.tail<3>().dot(a.tail<3>()) < 0.05 * c.tail<3>().norm()) continue;  // attached shadow
            A += a * a.transpose();
            b += a * is[k];
            ++n;
        }
        if (n < 16 && pass == 0) throw InvalidInputError("estimateLightFromNormals: fewer than 16 usable pixels");
        if (n < 16) {  // the light of the last pass lit almost nothing: it faces away (see below)
            linearLit = false;
            break;
        }
        c = A.ldlt().solve(b);
        est.samples = n;
    }
    // The linear fit is only trusted when its light falls on the side the surface faces: on a real
    // photo whose shading barely follows the mesh (soft frontal light, albedo changes, a fitted
    // face) it can point behind the face (most pixels n . l <= 0; the Biden portrait gave
    // (0.30, -0.13, 0.94) for normals facing -z). Then the clamped model c0 + c1 max(0, n . l),
    // c0, c1 >= 0, is searched over directions within 60 deg of the mean normal (a portrait's key light;
    // a wider cone lets a grazing light explain a bright rim with ambient ~0.9).
    std::vector<Eigen::Vector3d> ns;
    ns.reserve(raw.size());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& r : raw) {
        ns.push_back(r.normalized());
        mean += ns.back();
    }
    const double g = c.tail<3>().norm();
    const Eigen::Vector3d lin = g > 1e-9 ? Eigen::Vector3d(c.tail<3>() / g) : Eigen::Vector3d::Zero();
    long long lit = 0;
    for (const auto& nn : ns) lit += nn.dot(lin) > 0.0;
    // Accepted only inside the same 60 deg cone around the mean normal that the search below
    // covers: a grazing linear light (Biden with the shading-fitted face: (-0.99, -0.11, -0.02),
    // ambient 0) explains the rim and scales nothing.
    const bool inCone = mean.norm() > 1e-9 && lin.dot(mean.normalized()) >= std::cos(60.0 * 3.14159265358979323846 / 180.0);
    if (linearLit && g > 1e-9 && inCone && 2 * lit >= (long long)ns.size()) {
        est.light.direction = lin;
        est.light.ambient = std::clamp(c[0] / (c[0] + g), 0.0, 0.95);
    } else {
        if (!(mean.norm() > 1e-9)) throw InvalidInputError("estimateLightFromNormals: the normals cancel out");
        const Eigen::Vector3d m = mean.normalized();
        // an orthonormal frame (u, v, m)
        const Eigen::Vector3d u = (std::abs(m.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(m).normalized();
        const Eigen::Vector3d v = m.cross(u);
        auto dir = [&](double th, double ph) {
            return Eigen::Vector3d(std::cos(th) * m + std::sin(th) * (std::cos(ph) * u + std::sin(ph) * v));
        };
        const double deg = 3.14159265358979323846 / 180.0;
        double best = 1e300, bt = 0, bp = 0, b0 = 0, b1 = 0;
        auto tryDir = [&](double th, double ph) {
            double c0, c1;
            const double r = clampedLambertFit(ns, is, dir(th, ph), c0, c1);
            if (r < best) { best = r; bt = th; bp = ph; b0 = c0; b1 = c1; }
        };
        for (int t = 0; t <= 12; ++t)
            for (int q = 0; q < (t ? 24 : 1); ++q) tryDir(5.0 * t * deg, 15.0 * q * deg);
        const double t0 = bt, p0 = bp;
        for (int t = -5; t <= 5; ++t)
            for (int q = -7; q <= 7; ++q) tryDir(std::clamp(t0 + t * deg, 0.0, 60.0 * deg), p0 + q * deg);
        if (!(b1 > 1e-9)) throw InvalidInputError("estimateLightFromNormals: image shading does not depend on the normals");
        est.light.direction = dir(bt, bp);
        est.light.ambient = std::clamp(b0 / (b0 + b1), 0.0, 0.95);
        est.method = "normals (clamped search: the linear fit's light lay more than 60 deg from the mean normal or lit under half the pixels)";
        c << b0, b1 * est.light.direction;
        long long used = 0;
        for (const auto& nn : ns) used += nn.dot(est.light.direction) > 0.0;
        est.samples = used;
    }
    double se = 0;
    long long n = 0;
    for (int y = 0; y < lum.rows; ++y)
        for (int x = 0; x < lum.cols; ++x) {
            if (!mask.empty() && !mask.at<uchar>(y, x)) continue;
            const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
            if (cv::norm(nv) < 0.5) continue;
            const double pred = c[0] + std::max(0.0, c[1] * nv[0] + c[2] * nv[1] + c[3] * nv[2]);
            se += (pred - lum.at<float>(y, x)) * (pred - lum.at<float>(y, x));
            ++n;
        }
    est.residual = n ? std::sqrt(se / double(n)) : 0.0;
    return est;
}

namespace {

double spreadOf(const ExemplarSet& s) {
    std::vector<float> v;
    for (const Exemplar& e : s.exemplars)
        for (int i = 0; i < int(e.gx.total()); i += 3) {
            v.push_back(e.gx.at<float>(i));
            v.push_back(e.gy.at<float>(i));
        }
    return detail::robustSpread(std::move(v));
}

}  // namespace

LightEstimate estimateLightFromGradients(const cv::Mat& gradientXY, const cv::Mat& mask, const ExemplarSet& set,
                                         const LightSearchOptions& o) {
    set.validate("estimateLightFromGradients: exemplar set");
    if (gradientXY.empty() || gradientXY.type() != CV_32FC2)
        throw InvalidInputError("estimateLightFromGradients: input gradient must be CV_32FC2");
    if (!(o.azimuthStepDeg > 0) || o.elevationsDeg.empty() || o.maxSide < 32)
        throw InvalidInputError("estimateLightFromGradients: bad search options");
    // a full-resolution crop of at most maxSide^2 where the masked gradient energy is largest
    // (downsampling would blur the 2-8 px furrows that carry the light's signature)
    cv::Mat energy;
    {
        std::vector<cv::Mat> p;
        cv::split(gradientXY, p);
        energy = p[0].mul(p[0]) + p[1].mul(p[1]);
        if (!mask.empty()) energy.setTo(0, mask == 0);
    }
    const int cw = std::min(gradientXY.cols, o.maxSide), ch = std::min(gradientXY.rows, o.maxSide);
    cv::Rect best(0, 0, cw, ch);
    double bestSum = -1;
    for (int y = 0; y + ch <= gradientXY.rows; y += std::max(1, ch / 4))
        for (int x = 0; x + cw <= gradientXY.cols; x += std::max(1, cw / 4)) {
            const double sum = cv::sum(energy(cv::Rect(x, y, cw, ch)))[0];
            if (sum > bestSum) { bestSum = sum; best = cv::Rect(x, y, cw, ch); }
        }
    const cv::Mat g = gradientXY(best).clone();
    const cv::Mat m = mask.empty() ? cv::Mat() : mask(best).clone();
    ExemplarSet small;  // every other exemplar (rotations 0, 60, 120 of six) keeps the search cheap
    for (int i = 0; i < set.size(); i += set.size() > 3 ? 2 : 1) small.exemplars.push_back(set.exemplars[i]);
    SynthOptions so;
    so.pyramidLevels = 1;
    so.emIterations = 0;
    so.enrichmentK = 0;
    so.randomCandidates = 1;  // no k-NN tables here: the random candidates are the only jumps between exemplars
    so.pmIterationsFirst = 4;
    so.threads = o.threads;
    so.seed = o.seed;
    so.restoreSpread = false;
    so.exemplarGradients = ExemplarGradients::Texture;  // the candidate set is already relit
    const double exMm = small.exemplars.front().mmPerPixel;
    std::vector<cv::Mat> gp;
    cv::split(g, gp);
    auto evaluate = [&](double az, double el) {
        const Light L = lightFromAngles(az, el, o.ambient);
        const ExemplarSet relit = relightExemplarSet(small, L);
        const SynthResult r = synthesize(g, m, relit, so);
        const double s = spreadOf(relit);
        const double energy = r.meanPatchDistance / std::max(1e-12, s * s);
        if (!o.rerender) return std::make_pair(energy, r.windows);
        // Re-render consistency: windows matched independently can each fit a wrong light,
        // but their voted height then disagrees with itself; shade it under L again and
        // compare with the (contrast-normalized) input.
        cv::Mat sx, sy;
        sobelGradient(shadeHeight(r.height, exMm, L), sx, sy);
        const float c = float(r.contrastScale);
        double num = 0, den = 0;
        for (int y = 2; y < g.rows - 2; ++y)
            for (int x = 2; x < g.cols - 2; ++x) {
                if (!m.empty() && !m.at<uchar>(y, x)) continue;
                const float ax = c * gp[0].at<float>(y, x), ay = c * gp[1].at<float>(y, x);
                const float dx = sx.at<float>(y, x) - ax, dy = sy.at<float>(y, x) - ay;
                num += dx * dx + dy * dy;
                den += ax * ax + ay * ay;
            }
        // Both must be small: the matching energy alone is nearly flat over +-60 deg of
        // azimuth, the re-render residual alone is sharper but biased (synth_bench).
        return std::make_pair(energy * num / std::max(1e-30, den), r.windows);
    };
    double bestE = 1e300, bestAz = 0, bestEl = o.elevationsDeg.front();
    long long windows = 0;
    for (double el : o.elevationsDeg)
        for (double az = -180; az < 180 - 1e-9; az += o.azimuthStepDeg) {
            const auto [e, n] = evaluate(az, el);
            windows = n;
            if (e < bestE) { bestE = e; bestAz = az; bestEl = el; }
        }
    for (double step = o.azimuthStepDeg / 2; step >= 4.9; step /= 2)
        for (double az : {bestAz - step, bestAz + step}) {
            const double e = evaluate(az, bestEl).first;
            if (e < bestE) { bestE = e; bestAz = az; }
        }
    LightEstimate est;
    est.method = "gradients";
    est.light = lightFromAngles(std::remainder(bestAz, 360.0), bestEl, o.ambient);
    est.residual = bestE;
    est.samples = windows;
    return est;
}

}  // namespace wrinkle
