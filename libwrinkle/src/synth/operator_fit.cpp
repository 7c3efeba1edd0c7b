// Learned linear gradient operator and the height refinement through it
// (synth/operator_fit.hpp).
#include "wrinkle/synth/operator_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {

void correlate(const cv::Mat& src, const cv::Mat& k, cv::Mat& dst) {
    cv::filter2D(src, dst, CV_32F, k, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
}

cv::Mat flipped(const cv::Mat& k) {
    cv::Mat f;
    cv::flip(k, f, -1);
    return f;
}

// weights: the mask without a rim of r pixels (zero borders there)
cv::Mat dataWeights(const cv::Mat& mask, cv::Size sz, int r) {
    cv::Mat w(sz, CV_32F, cv::Scalar(0));
    if (sz.width > 2 * r && sz.height > 2 * r) w(cv::Rect(r, r, sz.width - 2 * r, sz.height - 2 * r)).setTo(1.0f);
    if (!mask.empty()) w.setTo(0.0f, mask == 0);
    return w;
}

double explained(const LinearGradientOperator& op, const cv::Mat& h, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& w) {
    cv::Mat ax, ay;
    op.apply(h, ax, ay);
    const cv::Mat rx = (ax - gx).mul(w), ry = (ay - gy).mul(w);
    const double num = rx.dot(rx) + ry.dot(ry);
    const double den = gx.mul(w).dot(gx) + gy.mul(w).dot(gy);
    return den > 0 ? 1.0 - num / den : 0.0;
}

}  // namespace

void LinearGradientOperator::apply(const cv::Mat& h, cv::Mat& gx, cv::Mat& gy) const {
    correlate(h, kx, gx);
    correlate(h, ky, gy);
}

LinearGradientOperator fitGradientOperator(const cv::Mat& h, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                           const OperatorFitOptions& o) {
    if (h.empty() || h.type() != CV_32FC1 || gx.size() != h.size() || gy.size() != h.size() || gx.type() != CV_32FC1 ||
        gy.type() != CV_32FC1)
        throw InvalidInputError("fitGradientOperator: need CV_32F height, gx, gy of one size");
    if (o.kernelSize < 3 || o.kernelSize > 9 || o.kernelSize % 2 == 0 || o.sampleStride < 1 || !(o.ridge >= 0))
        throw InvalidInputError("fitGradientOperator: kernelSize must be odd in [3, 9], sampleStride >= 1, ridge >= 0");
    const int k = o.kernelSize, r = k / 2, n = k * k;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd bx = Eigen::VectorXd::Zero(n), by = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd v(n);
    long long samples = 0;
    for (int y = r; y < h.rows - r; y += o.sampleStride)
        for (int x = r; x < h.cols - r; x += o.sampleStride) {
            if (!mask.empty() && !mask.at<uchar>(y, x)) continue;
            for (int j = 0; j < k; ++j) {
                const float* row = h.ptr<float>(y - r + j) + (x - r);
                for (int i = 0; i < k; ++i) v[j * k + i] = row[i];
            }
            A.selfadjointView<Eigen::Lower>().rankUpdate(v);
            bx += v * double(gx.at<float>(y, x));
            by += v * double(gy.at<float>(y, x));
            ++samples;
        }
    LinearGradientOperator op;
    op.kx = cv::Mat::zeros(k, k, CV_32F);
    op.ky = cv::Mat::zeros(k, k, CV_32F);
    if (samples < n) return op;
    A = A.selfadjointView<Eigen::Lower>();
    const double ridge = o.ridge * A.diagonal().mean() + 1e-30;
    A.diagonal().array() += ridge;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
    const Eigen::VectorXd cx = ldlt.solve(bx), cy = ldlt.solve(by);
    for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
            op.kx.at<float>(j, i) = float(cx[j * k + i]);
            op.ky.at<float>(j, i) = float(cy[j * k + i]);
        }
    return op;
}

OperatorFitResult fitHeightToOperator(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                      const OperatorFitOptions& o) {
    if (!mask.empty() && (mask.size() != heightMm.size() || mask.type() != CV_8UC1))
        throw InvalidInputError("fitHeightToOperator: mask must be CV_8U of the height's size");
    if (!(o.priorWeight > 0) || o.rounds < 1 || o.cgIterations < 1)
        throw InvalidInputError("fitHeightToOperator: priorWeight must be > 0, rounds and cgIterations >= 1");
    OperatorFitResult R;
    R.op = fitGradientOperator(heightMm, gx, gy, mask, o);
    const cv::Mat w = dataWeights(mask, heightMm.size(), o.kernelSize / 2);
    R.explainedBefore = explained(R.op, heightMm, gx, gy, w);
    cv::Mat H = heightMm.clone();
    const cv::Mat H0 = heightMm;
    double lambdaMax = 0;  // of the first round's operator; later rounds' kernels differ little
    for (int round = 0; round < o.rounds; ++round) {
        if (round > 0) R.op = fitGradientOperator(H, gx, gy, mask, o);
        const cv::Mat fx = flipped(R.op.kx), fy = flipped(R.op.ky);
        cv::Mat tx, ty, ux, uy;
        double mu = 0;
        // A d = K^T W K d + mu d
        // in place on reused planes: a fresh 1 MB plane per operation cost more than the filters
        auto apply = [&](const cv::Mat& d, cv::Mat& out) {
            correlate(d, R.op.kx, tx);
            correlate(d, R.op.ky, ty);
            cv::multiply(tx, w, tx);
            cv::multiply(ty, w, ty);
            correlate(tx, fx, ux);
            correlate(ty, fy, uy);
            cv::add(ux, uy, out);
            cv::scaleAdd(d, mu, out, out);
        };
        // mu from the largest eigenvalue of K^T W K (power iteration, fixed start)
        cv::Mat p(H.size(), CV_32F), Ap;
        if (round == 0) {
            cv::RNG rng(12345);
            rng.fill(p, cv::RNG::NORMAL, 0, 1);
            for (int it = 0; it < 10; ++it) {
                p /= std::max(1e-30, cv::norm(p));
                apply(p, Ap);
                Ap.copyTo(p);
                lambdaMax = cv::norm(p);
            }
        }
        if (!(lambdaMax > 0)) break;
        mu = o.priorWeight * lambdaMax;
        // (K^T W K + mu) H = K^T W g + mu H0, CG from the current H
        cv::Mat rhs;
        {
            cv::Mat wx = gx.mul(w), wy = gy.mul(w);
            correlate(wx, fx, ux);
            correlate(wy, fy, uy);
            rhs = ux + uy + mu * H0;
        }
        cv::Mat AH;
        apply(H, AH);
        cv::Mat res = rhs - AH;
        res.copyTo(p);
        double rr = res.dot(res);
        const double rr0 = rr;
        for (int it = 0; it < o.cgIterations && rr > o.cgTolerance * o.cgTolerance * rr0; ++it) {
            apply(p, Ap);
            const double pAp = p.dot(Ap);
            if (!(pAp > 0)) break;
            const double alpha = rr / pAp;
            cv::scaleAdd(p, alpha, H, H);
            cv::scaleAdd(Ap, -alpha, res, res);
            const double rrNew = res.dot(res);
            cv::scaleAdd(p, rrNew / rr, res, p);
            rr = rrNew;
        }
    }
    R.explainedAfter = explained(R.op, H, gx, gy, w);
    R.height = H;
    return R;
}

}  // namespace wrinkle
