// Relighting and gradients never write into the caller's planes: Exemplar copies
// are shallow (cv::Mat headers share data), and a relit copy once overwrote the
// gradient channels of the set it was made from.
#include <gtest/gtest.h>

#include "bench/synth_skin_cases.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/light.hpp"
#include "synth/detail_specular.hpp"
#include "wrinkle/synth/specular.hpp"
#include "wrinkle/error.hpp"
#include <cmath>
#include "wrinkle/synth/synthesize.hpp"

using namespace wrinkle;

TEST(LightSharing, RelightingAndSobelLeaveTheSourceSetAlone) {
    skin::Light texLight;
    texLight.azimuthDeg = -120;
    const ExemplarSet set = skin::makeExemplarSet(48, 0.25, 3, texLight, 2);
    const cv::Mat gx0 = set.exemplars[0].gx.clone(), gy0 = set.exemplars[0].gy.clone();

    ExemplarSet heights = set;  // shallow: shares the planes
    for (auto& e : heights.exemplars) sobelGradient(e.h, e.gx, e.gy);
    EXPECT_EQ(cv::norm(set.exemplars[0].gx, gx0, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(heights.exemplars[0].gx, gx0, cv::NORM_INF), 0.0);

    const ExemplarSet relit = relightExemplarSet(set, lightFromAngles(0, 30));
    EXPECT_EQ(cv::norm(set.exemplars[0].gx, gx0, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(set.exemplars[0].gy, gy0, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(relit.exemplars[0].gx, gx0, cv::NORM_INF), 0.0);

    // A relit synthesis run leaves the caller's set as it was, too.
    SynthOptions o;
    o.hasLight = true;
    o.light = lightFromAngles(60, 40);
    o.enrichmentK = 0;
    skin::CaseOptions c;
    c.size = 32;
    c.furrows = 2;
    synthesize(gradientFromHeight(skin::makeHeight(c)), {}, set, o);
    EXPECT_EQ(cv::norm(set.exemplars[0].gx, gx0, cv::NORM_INF), 0.0);
}

TEST(Specular, HighlightsComeOutAndTheDiffuseShadingStays) {
    // a sphere of skin (linear albedo BGR 0.40 0.50 0.72) under a white key light with Blinn-Phong
    // highlights, gamma 2.2: the diffuse image's luminance follows the Lambertian shading, the photo's does not
    const int N = 96;
    const Eigen::Vector3d l = Eigen::Vector3d(-0.4, -0.4, -0.8).normalized(), view(0, 0, -1);
    const Eigen::Vector3d half = (l + view).normalized();
    const double albedo[3] = {0.40, 0.50, 0.72};
    cv::Mat photo(N, N, CV_8UC3, cv::Scalar(0, 0, 0)), mask = cv::Mat::zeros(N, N, CV_8U), lambert(N, N, CV_32F, cv::Scalar(0));
    auto encode = [](double v) { return cv::saturate_cast<uchar>(255.0 * std::pow(std::clamp(v, 0.0, 1.0), 1 / 2.2)); };
    for (int y = 0; y < N; ++y)
        for (int x = 0; x < N; ++x) {
            const double u = (x - N / 2.0 + 0.5) / (N / 2.0), v = (y - N / 2.0 + 0.5) / (N / 2.0), z2 = 1 - u * u - v * v;
            if (z2 < 0.05) continue;
            const Eigen::Vector3d n(u, v, -std::sqrt(z2));
            const double d = 0.1 + 0.8 * std::max(0.0, n.dot(l)), s = 0.3 * std::pow(std::max(0.0, n.dot(half)), 40);
            for (int c = 0; c < 3; ++c) photo.at<cv::Vec3b>(y, x)[c] = encode(albedo[c] * d + s);
            lambert.at<float>(y, x) = float(d);
            mask.at<uchar>(y, x) = 255;
        }
    const DiffuseImage r = removeSpecular(photo, mask);
    ASSERT_EQ(r.bgr.type(), CV_8UC3);
    // the skin colour found is the albedo's direction
    const double na = std::sqrt(albedo[0] * albedo[0] + albedo[1] * albedo[1] + albedo[2] * albedo[2]);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.skin[c], albedo[c] / na, 0.02) << r.report();
    // linear luminance against the Lambertian shading: the highlight is gone
    auto fit = [&](const cv::Mat& bgr) {  // RMS relative error of lum / shading about its mean
        std::vector<double> q;
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x) {
                if (!mask.at<uchar>(y, x)) continue;
                const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
                double lum = 0;
                for (int c = 0; c < 3; ++c) lum += std::pow(p[c] / 255.0, 2.2);
                q.push_back(lum / lambert.at<float>(y, x));
            }
        double m = 0, v = 0;
        for (double a : q) m += a;
        m /= double(q.size());
        for (double a : q) v += (a - m) * (a - m);
        return std::sqrt(v / double(q.size())) / m;
    };
    const double before = fit(photo), after = fit(r.bgr);
    EXPECT_GT(before, 0.05) << before;
    EXPECT_LT(after, 0.35 * before) << after << " vs " << before << "; " << r.report();
    // away from the highlight the photo is kept (within a few levels), and off the mask exactly
    const cv::Point dim(70, 70);  // lower right, facing away from the light's half vector
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.bgr.at<cv::Vec3b>(dim)[c], photo.at<cv::Vec3b>(dim)[c], 3);
    EXPECT_EQ(r.bgr.at<cv::Vec3b>(0, 0), photo.at<cv::Vec3b>(0, 0));
    EXPECT_THROW(removeSpecular(cv::Mat(8, 8, CV_32F), cv::Mat()), InvalidInputError);
    EXPECT_THROW(removeSpecular(photo, cv::Mat(4, 4, CV_8U)), InvalidInputError);
    EXPECT_THROW(removeSpecular(cv::Mat(N, N, CV_8UC3, cv::Scalar(200, 200, 200)), mask), InvalidInputError);  // grey: no chroma
}

TEST(Specular, TheLocalSkinColourAgreesWithTheGlobalOneOnUniformSkinAndKeepsTheHighlight) {
    // uniform skin (linear albedo BGR 0.40 0.50 0.72) with shading that varies across the patch and one
    // Gaussian highlight, gamma 2.2: the local skin colour (localSkinPx, a blur of the first pass's diffuse
    // colour) is the global one here, so both find the same highlight, and the true one
    const int W = 120, H = 80;
    const double albedo[3] = {0.40, 0.50, 0.72};
    cv::Mat photo(H, W, CV_8UC3), mask(H, W, CV_8U, cv::Scalar(255));
    auto encode = [](double v) { return cv::saturate_cast<uchar>(255.0 * std::pow(std::clamp(v, 0.0, 1.0), 1 / 2.2)); };
    const cv::Point spot(60, 40);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double d = 0.4 + 0.5 * x / double(W) + 0.1 * std::sin(y * 0.3);
            const double r2 = double((x - spot.x) * (x - spot.x) + (y - spot.y) * (y - spot.y));
            const double s = 0.25 * std::exp(-r2 / (2.0 * 5.0 * 5.0));
            for (int c = 0; c < 3; ++c) photo.at<cv::Vec3b>(y, x)[c] = encode(d * albedo[c] + s);
        }
    SpecularOptions global;
    global.localSkinPx = 0;
    SpecularOptions local;
    local.localSkinPx = 15;
    const DiffuseImage g = removeSpecular(photo, mask, global), l = removeSpecular(photo, mask, local);
    EXPECT_LT(cv::norm(g.specular, l.specular, cv::NORM_INF), 0.01) << g.report() << " / " << l.report();
    // the highlight's peak (s per unit white, 0.25 per channel = 0.25 sqrt 3) within 20 %, none far from it
    const double truePeak = 0.25 * std::sqrt(3.0);
    EXPECT_NEAR(l.specular.at<float>(spot), truePeak, 0.2 * truePeak) << l.report();
    EXPECT_LT(l.specular.at<float>(cv::Point(10, 10)), 0.01);
    EXPECT_LT(l.specular.at<float>(cv::Point(W - 10, H - 10)), 0.01);
    SpecularOptions bad;
    bad.localSkinPx = -1;
    EXPECT_THROW(removeSpecular(photo, mask, bad), InvalidInputError);
}

TEST(Specular, TwoRemovalsFromOneFirstPassEqualTheirOwnRemovals) {
    // the light stage takes its two removals (one skin colour; the local one for the depth scale) from one
    // global pass: each must be bit-for-bit the removal made on its own. A colour ramp (so the local skin
    // colour differs from the global one), a highlight, a mask that leaves a border out
    const int W = 96, H = 64;
    cv::Mat photo(H, W, CV_8UC3), mask(H, W, CV_8U, cv::Scalar(0));
    mask(cv::Rect(8, 6, W - 16, H - 12)).setTo(255);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double t = x / double(W), d = 0.5 + 0.3 * std::sin(y * 0.2);
            const double a[3] = {0.35 + 0.1 * t, 0.5, 0.75 - 0.15 * t};
            const double s = 0.3 * std::exp(-((x - 40) * (x - 40) + (y - 30) * (y - 30)) / 50.0);
            for (int c = 0; c < 3; ++c)
                photo.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(255.0 * std::pow(std::min(1.0, d * a[c] + s), 1 / 2.2));
        }
    SpecularOptions one, local;
    local.localSkinPx = 9;
    const detail::SpecularPass first = detail::specularFirstPass(photo, mask, one);
    const DiffuseImage a = detail::specularFinish(first, photo, mask, one), b = detail::specularFinish(first, photo, mask, local);
    const DiffuseImage ra = removeSpecular(photo, mask, one), rb = removeSpecular(photo, mask, local);
    EXPECT_EQ(cv::norm(a.specular, ra.specular, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.bgr, ra.bgr, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(b.specular, rb.specular, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(b.bgr, rb.bgr, cv::NORM_INF), 0.0);
    EXPECT_EQ(a.meanSpecular, ra.meanSpecular);
    EXPECT_EQ(b.meanSpecular, rb.meanSpecular);
    EXPECT_GT(cv::norm(a.specular, b.specular, cv::NORM_INF), 1e-4);  // the two removals do differ
    SpecularOptions otherGamma;
    otherGamma.gamma = 1.0;
    EXPECT_THROW(detail::specularFinish(first, photo, mask, otherGamma), InvalidInputError);
}
