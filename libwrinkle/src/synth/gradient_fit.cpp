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

// The Sobel / 8 pair of synth/gradient.hpp with zero borders, fused with a per-pixel
// step: f(i, Dx(p)[i], Dy(q)[i]) for every flat index i (p and q continuous CV_32F of
// one size; p == q for the gradient of one plane). Per row, the vertical [1 2 1] sum
// of p and the vertical difference of q, then the horizontal difference / [1 2 1]:
//   Dx = ([-1 0 1] x [1 2 1]^T) / 8,  Dy = ([1 2 1] x [-1 0 1]^T) / 8.
// Both kernels are antisymmetric, so each adjoint is the negated operator. One pass
// per fused step instead of a filter2D per plane plus element-wise passes.
template <class F>
void sobelEach(const cv::Mat& p, const cv::Mat& q, F f) {
    const int W = p.cols, H = p.rows;
    auto rows = [&](int y0, int y1) {
        std::vector<float> zero(size_t(W), 0.f), sb(size_t(W) + 2, 0.f), db(size_t(W) + 2, 0.f);
        float* sv = sb.data() + 1;  // sv[-1] = sv[W] = 0: the zero border
        float* dv = db.data() + 1;
        for (int y = y0; y < y1; ++y) {
            const float* pu = y > 0 ? p.ptr<float>(y - 1) : zero.data();
            const float* pm = p.ptr<float>(y);
            const float* pd = y + 1 < H ? p.ptr<float>(y + 1) : zero.data();
            const float* qu = y > 0 ? q.ptr<float>(y - 1) : zero.data();
            const float* qd = y + 1 < H ? q.ptr<float>(y + 1) : zero.data();
            for (int x = 0; x < W; ++x) {
                sv[x] = pu[x] + 2.f * pm[x] + pd[x];
                dv[x] = qd[x] - qu[x];
            }
            const size_t row = size_t(y) * size_t(W);
            for (int x = 0; x < W; ++x)
                f(row + size_t(x), 0.125f * (sv[x + 1] - sv[x - 1]), 0.125f * (dv[x - 1] + 2.f * dv[x] + dv[x + 1]));
        }
    };
    if (size_t(W) * size_t(H) < (size_t(1) << 16)) rows(0, H);
    else cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& r) { rows(r.start, r.end); }, 8);
}

// The gradient model linearized at one height, with its own workspace.
struct Model {
    const Light* light = nullptr;
    double mm = 1.0;
    cv::Mat a, b;  // relit: d shade / d (Dx H), d shade / d (Dy H) per pixel
    cv::Mat t3, t4;  // scratch

    Model(const Light* l, double mmPerPixel, cv::Size size, std::vector<cv::Mat>& planes) : light(l), mm(mmPerPixel) {
        // headers sharing the workspace's planes 0-3 (create() keeps a plane of the right size)
        int k = 0;
        for (cv::Mat* m : {&a, &b, &t3, &t4}) {
            planes[size_t(k)].create(size, CV_32F);
            *m = planes[size_t(k++)];
        }
    }

    // (Gx, Gy) = G(H); stores the derivatives for jacobian()/adjoint().
    void linearize(const cv::Mat& H, cv::Mat& Gx, cv::Mat& Gy) {
        float *gx = Gx.ptr<float>(), *gy = Gy.ptr<float>();
        if (!light) {
            sobelEach(H, H, [&](size_t i, float dx, float dy) { gx[i] = dx; gy[i] = dy; });
            return;
        }
        const Eigen::Vector3d l = light->direction.normalized();
        const float lx = float(l.x()), ly = float(l.y()), lz = float(l.z()), amb = float(light->ambient);
        const float inv = float(1.0 / mm);
        float *pa = a.ptr<float>(), *pb = b.ptr<float>(), *shade = t3.ptr<float>();
        sobelEach(H, H, [&](size_t i, float sx, float sy) {
            const float u = sx * inv, v = sy * inv;
            const float n = std::sqrt(u * u + v * v + 1.f);
            const float d = (-u * lx - v * ly + lz) / n;
            if (d <= 0) {
                pa[i] = pb[i] = 0.f;
                shade[i] = amb;
                return;
            }
            // d(d)/du = (-lx - d u / n) / n, chained through u = Dx(H) / mm
            pa[i] = (1.f - amb) * (-lx - d * u / n) / n * inv;
            pb[i] = (1.f - amb) * (-ly - d * v / n) / n * inv;
            shade[i] = amb + (1.f - amb) * d;
        });
        sobelEach(t3, t3, [&](size_t i, float dx, float dy) { gx[i] = dx; gy[i] = dy; });
    }
    // (Jx, Jy) = w * J d  (w: the data weights, or null for none)
    void jacobian(const cv::Mat& d, cv::Mat& Jx, cv::Mat& Jy, const float* w = nullptr) {
        float *jx = Jx.ptr<float>(), *jy = Jy.ptr<float>();
        auto store = [&](size_t i, float dx, float dy) {
            const float s = w ? w[i] : 1.f;
            jx[i] = s * dx;
            jy[i] = s * dy;
        };
        if (!light) {
            sobelEach(d, d, store);
            return;
        }
        const float *pa = P(a), *pb = P(b);
        float* u = t3.ptr<float>();
        sobelEach(d, d, [&](size_t i, float dx, float dy) { u[i] = pa[i] * dx + pb[i] * dy; });
        sobelEach(t3, t3, store);
    }
    // out = J^T (px, py) (+ m * add when add is given)
    void adjoint(const cv::Mat& px, const cv::Mat& py, cv::Mat& out, const float* add = nullptr, float m = 0.f) {
        float* o = out.ptr<float>();
        auto finish = [&](size_t i, float dx, float dy) { o[i] = -(dx + dy) + (add ? m * add[i] : 0.f); };
        if (!light) {
            sobelEach(px, py, finish);
            return;
        }
        const float *pa = P(a), *pb = P(b);
        float *u = t3.ptr<float>(), *v = t4.ptr<float>();
        sobelEach(px, py, [&](size_t i, float dx, float dy) {
            const float s = -(dx + dy);
            u[i] = pa[i] * s;
            v[i] = pb[i] * s;
        });
        sobelEach(t3, t4, finish);
    }
};

}  // namespace

GradientFitResult fitHeightToGradient(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                      double mmPerPixel, const Light* light, const GradientFitOptions& o) {
    GradientFitWorkspace workspace;
    return fitHeightToGradient(heightMm, gx, gy, mask, mmPerPixel, light, o, workspace);
}

GradientFitResult fitHeightToGradient(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                      double mmPerPixel, const Light* light, const GradientFitOptions& o,
                                      GradientFitWorkspace& ws) {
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
                                                        mask(roi).clone(), mmPerPixel, light, o, ws);
            cv::Mat full = heightMm.clone();
            sub.height.copyTo(full(roi));
            sub.height = full;
            return sub;
        }
    }
    const cv::Size sz = heightMm.size();
    ws.planes.resize(17);
    int next = 4;  // planes 0-3: the Model's
    auto plane = [&]() -> cv::Mat {
        cv::Mat& m = ws.planes[size_t(next++)];
        m.create(sz, CV_32F);
        return m;  // a header on the workspace's plane
    };
    // Data weights: the mask without the 2-pixel image rim (zero borders there).
    cv::Mat w = plane();
    w.setTo(0.0f);
    if (heightMm.cols > 4 && heightMm.rows > 4) w(cv::Rect(2, 2, heightMm.cols - 4, heightMm.rows - 4)).setTo(1.0f);
    if (!mask.empty()) w.setTo(0.0f, mask == 0);
    const double count = cv::sum(w)[0];
    GradientFitResult R;
    if (count < 1) {
        R.height = heightMm.clone();
        return R;
    }

    Model model(light, mmPerPixel, sz, ws.planes);
    cv::Mat H = plane();
    heightMm.copyTo(H);
    const cv::Mat H0 = heightMm.isContinuous() ? heightMm : heightMm.clone();
    const float* h0 = P(H0);
    const float* pw = P(w);
    cv::Mat Gx = plane(), Gy = plane(), rx = plane(), ry = plane(), jx = plane(), jy = plane();
    cv::Mat rhs = plane(), delta = plane(), r = plane(), p = plane(), Ap = plane();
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
        model.jacobian(d, jx, jy, pw);
        model.adjoint(jx, jy, out, P(d), float(mu));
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
    // Keep the EM result if the fit made the data term worse (it should not). The result
    // is the caller's own plane, not the workspace's.
    R.height = (R.dataAfter <= R.dataBefore ? H : heightMm).clone();
    return R;
}

}  // namespace wrinkle
