// The gradient-fidelity refinement after EM (synth/gradient_fit.hpp): it must
// move a flattened, blurred height toward the truth when the gradient model is
// known (Sobel of the height; Sobel of the height shaded under a light), keep
// what the data cannot see, and refuse bad input.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "bench/synth_skin_cases.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/gradient_fit.hpp"
#include "wrinkle/synth/light.hpp"
#include "wrinkle/synth/operator_fit.hpp"

using namespace wrinkle;

namespace {
constexpr double kMm = 0.25;

cv::Mat truthHeight(unsigned seed, double jitterDeg) {
    skin::CaseOptions o;
    o.size = 128;
    o.furrows = 6;
    o.jitterDeg = jitterDeg;
    o.seed = seed;
    return skin::makeHeight(o);
}

// What EM typically returns: flatter (0.7 of the spread), blurred, with bumps of
// wrongly placed windows (correlation with the truth about 0.85-0.9).
cv::Mat emLike(const cv::Mat& truth) {
    cv::Mat h, bumps(truth.size(), CV_32F);
    cv::GaussianBlur(truth, h, cv::Size(), 1.5);
    cv::RNG rng(99);
    rng.fill(bumps, cv::RNG::NORMAL, 0, 1);
    cv::GaussianBlur(bumps, bumps, cv::Size(), 2.0);
    cv::Scalar m, sd, tm, tsd;
    cv::meanStdDev(bumps, m, sd);
    cv::meanStdDev(truth, tm, tsd);
    return cv::Mat(h * 0.7 + bumps * (0.35 * tsd[0] / sd[0]));
}
}  // namespace

TEST(GradientFit, HeightGradientModelRecoversTheTruth) {
    const cv::Mat truth = truthHeight(3, 60);
    cv::Mat gx, gy;
    sobelGradient(truth, gx, gy);
    const cv::Mat h0 = emLike(truth);
    const GradientFitResult r = fitHeightToGradient(h0, gx, gy, {}, kMm, nullptr);
    const skin::Score before = skin::score(h0, truth), after = skin::score(r.height, truth);
    std::printf("  Sobel model: corr %.3f -> %.3f, spread %.2f -> %.2f, residual %.3g -> %.3g (%d CG iterations)\n",
                before.correlation, after.correlation, before.spreadRatio, after.spreadRatio, r.dataBefore, r.dataAfter,
                r.cgIterationsRun);
    EXPECT_LT(r.dataAfter, 0.2 * r.dataBefore);
    EXPECT_GT(after.correlation, before.correlation + 0.02);
    EXPECT_GT(after.correlation, 0.97);
    EXPECT_GT(after.spreadRatio, 0.8);
}

TEST(GradientFit, RelitModelSharpensTowardThePhoto) {
    const cv::Mat truth = truthHeight(5, 20);
    const Light light = lightFromAngles(-120, 45, 0.35);
    cv::Mat gx, gy;
    sobelGradient(shadeHeight(truth, kMm, light), gx, gy);
    const cv::Mat h0 = emLike(truth);
    const GradientFitResult r = fitHeightToGradient(h0, gx, gy, {}, kMm, &light);
    const skin::Score before = skin::score(h0, truth), after = skin::score(r.height, truth);
    std::printf("  relit model: corr %.3f -> %.3f, spread %.2f -> %.2f, residual %.3g -> %.3g (%d CG iterations)\n",
                before.correlation, after.correlation, before.spreadRatio, after.spreadRatio, r.dataBefore, r.dataAfter,
                r.cgIterationsRun);
    EXPECT_LT(r.dataAfter, 0.5 * r.dataBefore);
    EXPECT_GT(after.correlation, before.correlation + 0.02);
    EXPECT_GT(after.spreadRatio, before.spreadRatio);
}

TEST(GradientFit, OnlyTheMaskIsDataAndOutsideStaysNearThePrior) {
    const cv::Mat truth = truthHeight(7, 30);
    cv::Mat gx, gy;
    sobelGradient(truth, gx, gy);
    const cv::Mat h0 = emLike(truth);
    cv::Mat mask(truth.size(), CV_8U, cv::Scalar(0));
    mask(cv::Rect(20, 20, 60, 50)).setTo(255);
    const GradientFitResult r = fitHeightToGradient(h0, gx, gy, mask, kMm, nullptr);
    // Far from the mask (beyond the stencils' reach) nothing changes.
    EXPECT_EQ(cv::norm(r.height(cv::Rect(100, 100, 28, 28)), h0(cv::Rect(100, 100, 28, 28)), cv::NORM_INF), 0.0);
    const skin::Score in0 = skin::score(h0, truth, mask), in1 = skin::score(r.height, truth, mask);
    EXPECT_GT(in1.correlation, in0.correlation);
    // An empty mask: nothing to fit.
    const GradientFitResult none = fitHeightToGradient(h0, gx, gy, cv::Mat(truth.size(), CV_8U, cv::Scalar(0)), kMm, nullptr);
    EXPECT_EQ(cv::norm(none.height, h0, cv::NORM_INF), 0.0);
}

TEST(GradientFit, RejectsBadInput) {
    const cv::Mat h(16, 16, CV_32F, cv::Scalar(0)), g(16, 16, CV_32F, cv::Scalar(0));
    EXPECT_THROW(fitHeightToGradient(cv::Mat(), g, g, {}, kMm, nullptr), InvalidInputError);
    EXPECT_THROW(fitHeightToGradient(h, cv::Mat(8, 8, CV_32F), g, {}, kMm, nullptr), InvalidInputError);
    EXPECT_THROW(fitHeightToGradient(h, g, g, cv::Mat(16, 16, CV_32F), kMm, nullptr), InvalidInputError);
    EXPECT_THROW(fitHeightToGradient(h, g, g, {}, 0.0, nullptr), InvalidInputError);
    GradientFitOptions o;
    o.priorWeight = 0;
    EXPECT_THROW(fitHeightToGradient(h, g, g, {}, kMm, nullptr, o), InvalidInputError);
}

TEST(GradientFit, WorkspaceGivesTheSameResultsAndOwnOutputs) {
    const Light light = lightFromAngles(-120, 45, 0.35);
    const cv::Mat big = truthHeight(7, 30);
    const cv::Mat small = big(cv::Rect(10, 20, 80, 64)).clone();
    auto inputs = [&](const cv::Mat& truth, cv::Mat& gx, cv::Mat& gy) {
        sobelGradient(shadeHeight(truth, kMm, light), gx, gy);
        return emLike(truth);
    };
    cv::Mat bgx, bgy, sgx, sgy;
    const cv::Mat bh = inputs(big, bgx, bgy), sh = inputs(small, sgx, sgy);
    cv::Mat mask(small.size(), CV_8U, cv::Scalar(0));
    mask(cv::Rect(8, 8, 50, 40)).setTo(255);  // a region: the fit works in its box
    const GradientFitResult freshBig = fitHeightToGradient(bh, bgx, bgy, {}, kMm, &light);
    const GradientFitResult freshSmall = fitHeightToGradient(sh, sgx, sgy, mask, kMm, &light);

    GradientFitWorkspace ws;
    const GradientFitResult a = fitHeightToGradient(bh, bgx, bgy, {}, kMm, &light, {}, ws);
    const cv::Mat aCopy = a.height.clone();
    // another input of the same size: every plane is reused
    cv::Mat ogx, ogy;
    const cv::Mat other = truthHeight(8, 50);
    const cv::Mat oh = inputs(other, ogx, ogy);
    const GradientFitResult d = fitHeightToGradient(oh, ogx, ogy, {}, kMm, &light, {}, ws);
    const GradientFitResult b = fitHeightToGradient(sh, sgx, sgy, mask, kMm, &light, {}, ws);  // another size
    const GradientFitResult c = fitHeightToGradient(bh, bgx, bgy, {}, kMm, &light, {}, ws);
    EXPECT_FALSE(ws.planes.empty());
    EXPECT_EQ(cv::norm(a.height, freshBig.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(d.height, fitHeightToGradient(oh, ogx, ogy, {}, kMm, &light).height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(b.height, freshSmall.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(c.height, freshBig.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(a.cgIterationsRun, c.cgIterationsRun);
    // results are the caller's planes: later fits with the workspace leave them alone
    EXPECT_GT(cv::norm(a.height, d.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.height, aCopy, cv::NORM_INF), 0.0);
    for (const cv::Mat& p : ws.planes) EXPECT_NE(p.data, c.height.data);
}

// The operator fit (synth/operator_fit.hpp): no light is given; the kernels are fitted
// to the EM-like height and the photo's gradient, and the height refined through them.
TEST(GradientFit, OperatorFitRecoversAKnownLinearOperator) {
    const cv::Mat truth = truthHeight(7, 40);
    cv::Mat kx = (cv::Mat_<float>(3, 3) << 0, 0.5f, 0, 0, -1.f, 0, 0, 0.5f, 0);  // a second derivative along y
    cv::Mat ky = (cv::Mat_<float>(3, 3) << 0.25f, 0, -0.25f, 0, 0, 0, -0.25f, 0, 0.25f);
    cv::Mat gx, gy;
    cv::filter2D(truth, gx, CV_32F, kx, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
    cv::filter2D(truth, gy, CV_32F, ky, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
    OperatorFitOptions o;
    o.kernelSize = 5;
    o.ridge = 1e-9;
    const LinearGradientOperator op = fitGradientOperator(truth, gx, gy, {}, o);
    cv::Mat kx5 = cv::Mat::zeros(5, 5, CV_32F), ky5 = cv::Mat::zeros(5, 5, CV_32F);
    kx.copyTo(kx5(cv::Rect(1, 1, 3, 3)));
    ky.copyTo(ky5(cv::Rect(1, 1, 3, 3)));
    EXPECT_LT(cv::norm(op.kx, kx5, cv::NORM_INF), 1e-3);
    EXPECT_LT(cv::norm(op.ky, ky5, cv::NORM_INF), 1e-3);
}

TEST(GradientFit, OperatorFitRefinesAnEmLikeHeightTowardAShadedPhoto) {
    const cv::Mat truth = truthHeight(5, 30);
    const Light light = lightFromAngles(-100, 40, 0.3);  // unknown to the fit
    cv::Mat gx, gy;
    sobelGradient(shadeHeight(truth, kMm, light), gx, gy);
    const cv::Mat h0 = emLike(truth);
    const OperatorFitResult r = fitHeightToOperator(h0, gx, gy, {});
    const skin::Score before = skin::score(h0, truth), after = skin::score(r.height, truth);
    std::printf("  operator fit: corr %.3f -> %.3f, explained %.3f -> %.3f\n", before.correlation, after.correlation,
                r.explainedBefore, r.explainedAfter);
    EXPECT_GT(r.explainedAfter, r.explainedBefore);
    EXPECT_GT(after.correlation, before.correlation + 0.03);
    // bad input
    EXPECT_THROW(fitHeightToOperator(h0, gx(cv::Rect(0, 0, 8, 8)), gy, {}), InvalidInputError);
    OperatorFitOptions bad;
    bad.kernelSize = 4;
    EXPECT_THROW(fitHeightToOperator(h0, gx, gy, {}, bad), InvalidInputError);
}
