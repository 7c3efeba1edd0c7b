// Gauss-Newton + conjugate gradients for the gradient-fidelity refinement
// (synth/gradient_fit.hpp). All operators are 3x3 correlations with zero
// borders, so each adjoint is the correlation with the kernel turned 180 deg.
#include "wrinkle/synth/gradient_fit.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {

// Correlation into a preallocated `out` (no allocation: fresh 1 MB temporaries
// cost more than the 3x3 filters themselves).
void correlate(const cv::Mat& m, const cv::Mat& k, cv::Mat& out) {
    cv::filter2D(m, out, CV_32F, k, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
}

// Element-wise loops over continuous CV_32F planes of one size.
// (in parallel stripes when the planes are large; a region of a face photo is
// small, and there waking the thread pool ~1000 times per fit cost more than the loops)
template <class F>
void par(size_t n, F f) {
    if (n < (size_t(1) << 16)) {
        for (size_t i = 0; i < n; ++i) f(i);
        return;
    }
    cv::parallel_for_(cv::Range(0, int(n)), [&](const cv::Range& r) {
        for (int i = r.start; i < r.end; ++i) f(size_t(i));
    }, 8);
}
template <class F>
void each(cv::Mat& out, F f) {
    float* o = out.ptr<float>();
    par(out.total(), [&](size_t i) { o[i] = f(i); });
}
const float* P(const cv::Mat& m) { return m.ptr<float>(); }

// The gradient model linearized at one height, with its own workspace.
struct Model {
    const Light* light = nullptr;
    double mm = 1.0;
    cv::Mat kx, ky, kxT, kyT;  // Sobel / 8 and their 180-degree turns (adjoints)
    cv::Mat a, b;              // relit: d shade / d (Dx H), d shade / d (Dy H) per pixel
    cv::Mat t1, t2, t3, t4;    // scratch

    Model(const Light* l, double mmPerPixel, cv::Size size) : light(l), mm(mmPerPixel) {
        kx = (cv::Mat_<float>(3, 3) << -1, 0, 1, -2, 0, 2, -1, 0, 1) / 8.0f;
        ky = (cv::Mat_<float>(3, 3) << -1, -2, -1, 0, 0, 0, 1, 2, 1) / 8.0f;
        cv::flip(kx, kxT, -1);
        cv::flip(ky, kyT, -1);
        for (cv::Mat* m : {&a, &b, &t1, &t2, &t3, &t4}) m->create(size, CV_32F);
    }

    // (Gx, Gy) = G(H); stores the derivatives for jacobian()/adjoint().
    void linearize(const cv::Mat& H, cv::Mat& Gx, cv::Mat& Gy) {
        correlate(H, kx, t1);
        correlate(H, ky, t2);
        if (!light) {
            t1.copyTo(Gx);
            t2.copyTo(Gy);
            return;
        }
        const Eigen::Vector3d l = light->direction.normalized();
        const float lx = float(l.x()), ly = float(l.y()), lz = float(l.z()), amb = float(light->ambient);
        const float inv = float(1.0 / mm);
        const float *sx = P(t1), *sy = P(t2);
        float *pa = a.ptr<float>(), *pb = b.ptr<float>();
        each(t3, [&](size_t i) {
            const float u = sx[i] * inv, v = sy[i] * inv;
            const float n = std::sqrt(u * u + v * v + 1.f);
            const float d = (-u * lx - v * ly + lz) / n;
            if (d <= 0) {
                pa[i] = pb[i] = 0.f;
                return amb;
            }
            // d(d)/du = (-lx - d u / n) / n, chained through u = Dx(H) / mm
            pa[i] = (1.f - amb) * (-lx - d * u / n) / n * inv;
            pb[i] = (1.f - amb) * (-ly - d * v / n) / n * inv;
            return amb + (1.f - amb) * d;
        });
        correlate(t3, kx, Gx);
        correlate(t3, ky, Gy);
    }
    // (Jx, Jy) = J d
    void jacobian(const cv::Mat& d, cv::Mat& Jx, cv::Mat& Jy) {
        if (!light) {
            correlate(d, kx, Jx);
            correlate(d, ky, Jy);
            return;
        }
        correlate(d, kx, t1);
        correlate(d, ky, t2);
        const float *p1 = P(t1), *p2 = P(t2), *pa = P(a), *pb = P(b);
        each(t3, [&](size_t i) { return pa[i] * p1[i] + pb[i] * p2[i]; });
        correlate(t3, kx, Jx);
        correlate(t3, ky, Jy);
    }
    // out = J^T (px, py)
    void adjoint(const cv::Mat& px, const cv::Mat& py, cv::Mat& out) {
        correlate(px, kxT, t1);
        correlate(py, kyT, t2);
        const float *p1 = P(t1), *p2 = P(t2);
        if (!light) {
            each(out, [&](size_t i) { return p1[i] + p2[i]; });
            return;
        }
        const float *pa = P(a), *pb = P(b);
        each(t3, [&](size_t i) { return pa[i] * (p1[i] + p2[i]); });
        each(t4, [&](size_t i) { return pb[i] * (p1[i] + p2[i]); });
        correlate(t3, kxT, t1);
        correlate(t4, kyT, t2);
        each(out, [&](size_t i) { return p1[i] + p2[i]; });
    }
};

}  // namespace

GradientFitResult fitHeightToGradient(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                      double mmPerPixel, const Light* light, const GradientFitOptions& o) {
    if (heightMm.empty() || heightMm.type() != CV_32FC1) throw InvalidInputError("fitHeightToGradient: need a CV_32F height");
    if (gx.size() != heightMm.size() || gy.size() != heightMm.size() || gx.type() != CV_32FC1 || gy.type() != CV_32FC1)
        throw InvalidInputError("fitHeightToGradient: gx, gy must be CV_32F of the height's size");
    if (!mask.empty() && (mask.size() != heightMm.size() || mask.type() != CV_8UC1))
        throw InvalidInputError("fitHeightToGradient: mask must be CV_8U of the height's size");
    if (!(mmPerPixel > 0)) throw InvalidInputError("fitHeightToGradient: mmPerPixel must be > 0");
    if (!(o.priorWeight > 0) || o.gaussNewtonSteps < 1 || o.cgIterations < 1 || !(o.cgTolerance >= 0))
        throw InvalidInputError("fitHeightToGradient: priorWeight must be > 0, steps and iterations >= 1");

    // Work inside the mask's bounding box (+4 px: two stencils reach 2 px each).
    if (!mask.empty()) {
        const cv::Rect box = cv::boundingRect(mask);
        if (box.area() == 0) return {heightMm.clone(), 0, 0, 0};
        const cv::Rect roi = cv::Rect(box.x - 4, box.y - 4, box.width + 8, box.height + 8) & cv::Rect(cv::Point(), heightMm.size());
        if (roi.size() != heightMm.size()) {
            GradientFitResult sub = fitHeightToGradient(heightMm(roi).clone(), gx(roi).clone(), gy(roi).clone(),
                                                        mask(roi).clone(), mmPerPixel, light, o);
            cv::Mat full = heightMm.clone();
            sub.height.copyTo(full(roi));
            sub.height = full;
            return sub;
        }
    }
    // Data weights: the mask without the 2-pixel image rim (zero borders there).
    cv::Mat w(heightMm.size(), CV_32F, cv::Scalar(0));
    if (heightMm.cols > 4 && heightMm.rows > 4) w(cv::Rect(2, 2, heightMm.cols - 4, heightMm.rows - 4)).setTo(1.0f);
    if (!mask.empty()) w.setTo(0.0f, mask == 0);
    const double count = cv::sum(w)[0];
    GradientFitResult R;
    R.height = heightMm.clone();
    if (count < 1) return R;

    const cv::Size sz = heightMm.size();
    Model model(light, mmPerPixel, sz);
    cv::Mat H = heightMm.clone();
    const cv::Mat H0 = heightMm.isContinuous() ? heightMm : heightMm.clone();
    const float* h0 = P(H0);
    const float* pw = P(w);
    cv::Mat Gx(sz, CV_32F), Gy(sz, CV_32F), rx(sz, CV_32F), ry(sz, CV_32F), jx(sz, CV_32F), jy(sz, CV_32F);
    cv::Mat rhs(sz, CV_32F), delta(sz, CV_32F), r(sz, CV_32F), p(sz, CV_32F), Ap(sz, CV_32F);
    const cv::Mat gxc = gx.isContinuous() ? gx : gx.clone(), gyc = gy.isContinuous() ? gy : gy.clone();
    const float *pgx = P(gxc), *pgy = P(gyc);
    auto dataTerm = [&]() {
        model.linearize(H, Gx, Gy);
        const float *ax = P(Gx), *ay = P(Gy);
        each(rx, [&](size_t i) { return pw[i] * (ax[i] - pgx[i]); });
        each(ry, [&](size_t i) { return pw[i] * (ay[i] - pgy[i]); });
        return (rx.dot(rx) + ry.dot(ry)) / count;
    };
    // A d = J^T W J d + mu d   (W = diag(w), w in {0, 1})
    double mu = 0;
    auto apply = [&](const cv::Mat& d, cv::Mat& out) {
        model.jacobian(d, jx, jy);
        float *qx = jx.ptr<float>(), *qy = jy.ptr<float>();
        par(jx.total(), [&](size_t i) {
            qx[i] *= pw[i];
            qy[i] *= pw[i];
        });
        model.adjoint(jx, jy, out);
        float* po = out.ptr<float>();
        const float* pd = P(d);
        const float m = float(mu);
        par(out.total(), [&](size_t i) { po[i] += m * pd[i]; });
    };
    const int steps = light ? o.gaussNewtonSteps : 1;
    for (int step = 0; step < steps; ++step) {
        const double data = dataTerm();
        if (step == 0) {
            R.dataBefore = data;
            // mu relative to the largest eigenvalue of J^T W J (power iteration from a
            // fixed pseudo-random start), so priorWeight is dimensionless.
            cv::RNG rng(12345);
            rng.fill(p, cv::RNG::NORMAL, 0, 1);
            double lambdaMax = 0;
            for (int it = 0; it < 12; ++it) {
                p /= std::max(1e-30, cv::norm(p));
                apply(p, Ap);  // mu = 0 here
                Ap.copyTo(p);
                lambdaMax = cv::norm(p);
            }
            if (!(lambdaMax > 0)) return R;
            mu = o.priorWeight * lambdaMax;
        }
        // (J^T W J + mu) delta = -J^T W r - mu (H - H0), by conjugate gradients from 0
        model.adjoint(rx, ry, rhs);
        {
            float* pr = rhs.ptr<float>();
            const float* ph = P(H);
            const float m = float(mu);
            par(rhs.total(), [&](size_t i) { pr[i] = -pr[i] - m * (ph[i] - h0[i]); });
        }
        delta.setTo(0.0f);
        rhs.copyTo(r);
        rhs.copyTo(p);
        double rr = r.dot(r);
        const double rr0 = rr;
        for (int it = 0; it < o.cgIterations && rr > o.cgTolerance * o.cgTolerance * rr0; ++it) {
            apply(p, Ap);
            const double pAp = p.dot(Ap);
            if (!(pAp > 0)) break;
            const float alpha = float(rr / pAp);
            float *pd = delta.ptr<float>(), *pr = r.ptr<float>(), *pp = p.ptr<float>();
            const float* pap = P(Ap);
            par(r.total(), [&](size_t i) {
                pd[i] += alpha * pp[i];
                pr[i] -= alpha * pap[i];
            });
            const double rrNew = r.dot(r);
            const float beta = float(rrNew / rr);
            par(p.total(), [&](size_t i) { pp[i] = pr[i] + beta * pp[i]; });
            rr = rrNew;
            ++R.cgIterationsRun;
        }
        H += delta;
    }
    R.dataAfter = dataTerm();
    // Keep the EM result if the fit made the data term worse (it should not).
    R.height = R.dataAfter <= R.dataBefore ? H : heightMm.clone();
    return R;
}

}  // namespace wrinkle
