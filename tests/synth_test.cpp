// Tests of the synth module (paper 3.3): exemplar sets, gradients, the EM engine.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/exemplar_set.hpp"
#include "wrinkle/synth/gradient.hpp"

using namespace wrinkle;

namespace {

// A small height field with furrows (mm) and its gradient exemplar.
Exemplar makeExemplar(int size, unsigned seed, const std::string& name) {
    cv::RNG rng(seed);
    cv::Mat h(size, size, CV_32F, cv::Scalar(0));
    for (int k = 0; k < 6; ++k) {
        const double y0 = rng.uniform(0.0, double(size)), width = rng.uniform(2.0, 6.0);
        const double depth = rng.uniform(0.1, 0.8), tilt = rng.uniform(-0.3, 0.3), phase = rng.uniform(0.0, 6.28);
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                const double d = (y - y0 - tilt * x - 2.0 * std::sin(x * 0.05 + phase)) / width;
                h.at<float>(y, x) -= float(depth * std::exp(-d * d));
            }
    }
    Exemplar e;
    e.name = name;
    e.h = h;
    sobelGradient(h, e.gx, e.gy);
    e.mmPerPixel = 0.25;
    return e;
}

}  // namespace

TEST(ExemplarSet, SaveLoadRoundTrip) {
    ExemplarSet set;
    set.exemplars.push_back(makeExemplar(32, 1, "a"));
    set.exemplars.push_back(makeExemplar(24, 2, "b/odd name"));
    set.exemplars[1].mask = cv::Mat(24, 24, CV_8U, cv::Scalar(255));
    set.exemplars[1].mask(cv::Rect(0, 0, 5, 5)).setTo(0);
    set.exemplars[1].rotationDeg = 30;
    set.lambdaHint = 7;
    const auto dir = test::tempDir("exset");
    set.save(dir.string());
    const ExemplarSet back = ExemplarSet::load(dir.string());
    ASSERT_EQ(back.size(), 2);
    EXPECT_EQ(back.exemplars[1].name, "b/odd name");
    EXPECT_DOUBLE_EQ(back.exemplars[1].rotationDeg, 30);
    EXPECT_DOUBLE_EQ(back.lambdaHint, 7);
    EXPECT_EQ(cv::norm(back.exemplars[0].h, set.exemplars[0].h, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(back.exemplars[0].gy, set.exemplars[0].gy, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::countNonZero(back.exemplars[1].validMask()), 24 * 24 - 25);
    std::filesystem::remove_all(dir);
}

TEST(ExemplarSet, BadInputErrors) {
    ExemplarSet empty;
    EXPECT_THROW(empty.validate(), InvalidInputError);
    ExemplarSet set;
    set.exemplars.push_back(makeExemplar(16, 3, "a"));
    set.exemplars[0].gx = cv::Mat(15, 16, CV_32F, cv::Scalar(0));
    EXPECT_THROW(set.validate(), InvalidInputError);
    set.exemplars[0] = makeExemplar(16, 3, "a");
    set.exemplars[0].h.at<float>(4, 4) = NAN;
    EXPECT_THROW(set.validate(), InvalidInputError);
    EXPECT_THROW(ExemplarSet::load("/nonexistent/folder"), IoError);
}

TEST(Gradient, SobelScaleIsPerPixelDerivative) {
    cv::Mat ramp(9, 9, CV_32F);
    for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 9; ++x) ramp.at<float>(y, x) = 0.5f * x - 0.25f * y;
    const cv::Mat g = gradientFromHeight(ramp);
    EXPECT_NEAR(g.at<cv::Vec2f>(4, 4)[0], 0.5f, 1e-6);
    EXPECT_NEAR(g.at<cv::Vec2f>(4, 4)[1], -0.25f, 1e-6);
    cv::Mat bgr(9, 9, CV_8UC3, cv::Scalar(255, 255, 255));
    bgr.colRange(0, 4).setTo(cv::Scalar(0, 0, 0));
    const cv::Mat gi = gradientFromImage(bgr);
    EXPECT_NEAR(gi.at<cv::Vec2f>(4, 4)[0], 0.5f, 1e-5);  // (1 - 0) / 2 at the edge
}
