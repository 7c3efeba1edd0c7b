// Tests of the synth module (paper 3.3): exemplar sets, gradients, the EM engine.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/synth/exemplar_set.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/gradient_kind.hpp"
#include "wrinkle/synth/light.hpp"
#include "wrinkle/synth/line_directions.hpp"
#include "wrinkle/synth/synthesize.hpp"
#include "bench/synth_skin_cases.hpp"

using namespace wrinkle;

namespace {

std::string readAll(const std::filesystem::path& p) {
    std::ifstream is(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(is), {});
}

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

namespace {

struct SmallCase {
    ExemplarSet set;
    cv::Mat truth, gradient;
};

// A 48x48 shaded photo against three 40x40 texture exemplars (same light).
SmallCase smallCase(unsigned seed = 5) {
    SmallCase c;
    skin::Light light;
    c.set = skin::makeExemplarSet(40, 0.25, 11, light, 3);
    skin::CaseOptions o;
    o.size = 48;
    o.furrows = 4;
    o.seed = seed;
    c.truth = skin::makeHeight(o);
    c.gradient = gradientFromImage(skin::shade(c.truth, 0.25, light, {0.5, 0.6, 0.8}, 0.8));
    return c;
}

}  // namespace

TEST(Synthesize, FastEngineMatchesExactDistances) {
    const SmallCase c = smallCase();
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Texture;
    o.pyramidLevels = 1;
    o.emIterations = 0;  // the gradient-only pass: the same search problem for both engines
    o.engine = NnEngine::Exact;
    const SynthResult exact = synthesize(c.gradient, {}, c.set, o);
    o.engine = NnEngine::PatchMatch;
    const SynthResult fast = synthesize(c.gradient, {}, c.set, o);
    ASSERT_GT(exact.meanPatchDistance, 0);
    EXPECT_GE(fast.meanPatchDistance, exact.meanPatchDistance * 0.999);  // exact is a lower bound
    EXPECT_LE(fast.meanPatchDistance, exact.meanPatchDistance * 1.10);
}

// Regression: with emIterations = 0 and a pyramid, the finer levels ran no pass
// at all and the result was an empty height (a crash in synth_bench).
TEST(Synthesize, NoEmIterationsWithPyramidMatchesEveryLevel) {
    skin::Light light;
    const ExemplarSet set = skin::makeExemplarSet(64, 0.25, 11, light, 2);
    skin::CaseOptions co;
    co.size = 96;  // >= 2 x 8 windows per side at the coarse level
    co.furrows = 5;
    const cv::Mat gradient = gradientFromImage(skin::shade(skin::makeHeight(co), 0.25, light));
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Texture;
    o.pyramidLevels = 2;
    o.emIterations = 0;
    for (NnEngine e : {NnEngine::Exact, NnEngine::PatchMatch}) {
        o.engine = e;
        const SynthResult r = synthesize(gradient, {}, set, o);
        ASSERT_EQ(r.height.size(), gradient.size());
        ASSERT_EQ(r.energyLevel.size(), 2u);
        EXPECT_EQ(r.energyLevel[0], 1);                  // coarse first
        EXPECT_EQ(r.energyLevel[1], 0);
        EXPECT_EQ(r.energy.size(), 2u);                  // one gradient-only pass per level
        EXPECT_GE(r.matchExemplar.at<int>(20, 20), 0);
        EXPECT_GT(cv::norm(r.height), 0.0);
        EXPECT_GT(r.meanPatchDistance, 0.0);
    }
}

TEST(Synthesize, FastEngineFinalEnergyWithinFivePercent) {
    // EM trajectories of the two engines differ, so the ratio of one case is noisy
    // (0.95-1.10): compare the mean over three cases.
    double ratio = 0;
    for (unsigned seed : {6u, 7u, 8u}) {
        const SmallCase c = smallCase(seed);
        SynthOptions o;
        o.exemplarGradients = ExemplarGradients::Texture;
        o.pyramidLevels = 1;
        o.emIterations = 2;
        o.engine = NnEngine::Exact;
        const SynthResult exact = synthesize(c.gradient, {}, c.set, o);
        o.engine = NnEngine::PatchMatch;
        const SynthResult fast = synthesize(c.gradient, {}, c.set, o);
        ASSERT_FALSE(exact.energy.empty());
        ratio += fast.energy.back() / exact.energy.back() / 3;
        EXPECT_GT(skin::score(fast.height, exact.height).correlation, 0.8);
    }
    EXPECT_NEAR(ratio, 1.0, 0.05);
}

TEST(Synthesize, OwnGradientReproducesExemplarHeight) {
    const SmallCase c = smallCase();
    const Exemplar& e = c.set.exemplars[1];
    cv::Mat g;
    cv::merge(std::vector<cv::Mat>{e.gx, e.gy}, g);
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Texture;
    o.restoreSpread = false;
    const SynthResult r = synthesize(g, {}, c.set, o);
    EXPECT_GE(skin::score(r.height, e.h).correlation, 0.99);
    // the same with relit exemplars: a photo of the exemplar's own height under a known light
    const Light light = lightFromAngles(-60, 45);
    const cv::Mat photo = gradientFromImage(shadeHeight(e.h, e.mmPerPixel, light));
    o.exemplarGradients = ExemplarGradients::Relit;
    o.hasLight = true;
    o.light = light;
    const SynthResult rr = synthesize(photo, {}, c.set, o);
    EXPECT_TRUE(rr.relit);
    EXPECT_GE(skin::score(rr.height, e.h).correlation, 0.99);
}

TEST(Synthesize, DeterministicForSeedAndIndependentOfThreads) {
    const SmallCase c = smallCase();
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Texture;
    o.threads = 1;
    const SynthResult a = synthesize(c.gradient, {}, c.set, o);
    const SynthResult b = synthesize(c.gradient, {}, c.set, o);
    o.threads = 3;
    const SynthResult t3 = synthesize(c.gradient, {}, c.set, o);
    EXPECT_EQ(cv::norm(a.height, b.height, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.height, t3.height, cv::NORM_INF), 0.0);
    o.seed = 2;
    const SynthResult d = synthesize(c.gradient, {}, c.set, o);
    EXPECT_GT(cv::norm(a.height, d.height, cv::NORM_INF), 0.0);
}

TEST(Synthesize, MaskLimitsTheWork) {
    const SmallCase c = smallCase();
    cv::Mat mask = cv::Mat::zeros(c.gradient.size(), CV_8U);
    mask(cv::Rect(10, 12, 20, 16)).setTo(255);
    const SynthResult r = synthesize(c.gradient, mask, c.set);
    cv::Mat outside;
    cv::bitwise_not(mask, outside);
    EXPECT_EQ(cv::countNonZero((r.height != 0) & outside), 0);
    EXPECT_GT(cv::countNonZero((r.height != 0) & mask), 20 * 16 / 2);
    EXPECT_EQ(r.matchExemplar.at<int>(0, 0), -1);
    EXPECT_GE(r.matchExemplar.at<int>(20, 20), 0);
    EXPECT_LT(r.windows, 48 * 48);
    const SynthResult none = synthesize(c.gradient, cv::Mat::zeros(c.gradient.size(), CV_8U), c.set);
    EXPECT_EQ(cv::countNonZero(none.height), 0);
}

TEST(Synthesize, BadInputErrors) {
    const SmallCase c = smallCase();
    EXPECT_THROW(synthesize(c.gradient, {}, ExemplarSet{}), InvalidInputError);
    EXPECT_THROW(synthesize(c.gradient, cv::Mat::zeros(10, 10, CV_8U), c.set), InvalidInputError);
    EXPECT_THROW(synthesize(cv::Mat::zeros(10, 10, CV_32F), {}, c.set), InvalidInputError);
    cv::Mat nan = c.gradient.clone();
    nan.at<cv::Vec2f>(3, 3)[1] = NAN;
    EXPECT_THROW(synthesize(nan, {}, c.set), InvalidInputError);
    SynthOptions o;
    o.patchSize = 4;
    EXPECT_THROW(synthesize(c.gradient, {}, c.set, o), InvalidInputError);
    ExemplarSet tiny;
    tiny.exemplars.push_back(makeExemplar(3, 1, "tiny"));
    EXPECT_THROW(synthesize(c.gradient, {}, tiny), InvalidInputError);
}

TEST(Synthesize, SetsBeyondThePackedMatchLimitsAreClearErrors) {
    // matches are packed in 4 bytes (detail_patches.hpp): <= 127 exemplars, sides <= 4096 px
    const SmallCase c = smallCase();
    ExemplarSet many;
    for (int i = 0; i < 128; ++i) many.exemplars.push_back(makeExemplar(8, unsigned(i + 1), "e" + std::to_string(i)));
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Texture;
    o.pyramidLevels = 1;
    o.cacheKnn = false;
    try {
        synthesize(c.gradient, {}, many, o);
        ADD_FAILURE() << "128 exemplars accepted";
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("at most 127 exemplars"), std::string::npos) << e.what();
    }
    many.exemplars.resize(127);
    EXPECT_NO_THROW(synthesize(c.gradient, {}, many, o));
    ExemplarSet wide;
    Exemplar strip = makeExemplar(8, 1, "strip");
    cv::resize(strip.h, strip.h, cv::Size(4100, 8));
    strip.gx = cv::Mat::zeros(strip.h.size(), CV_32F);
    strip.gy = cv::Mat::zeros(strip.h.size(), CV_32F);
    strip.mask = cv::Mat();
    wide.exemplars.push_back(strip);
    try {
        synthesize(c.gradient, {}, wide, o);
        ADD_FAILURE() << "a 4100 px wide exemplar accepted";
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("4100x8"), std::string::npos) << e.what();
    }
}

TEST(Light, NormalsLeastSquaresRecoversTheLight) {
    // a hemisphere of normals shaded with a known light (attached shadows included)
    const Light truth = lightFromAngles(-120, 40, 0.3);
    cv::Mat normals(64, 64, CV_32FC3), lum(64, 64, CV_32F);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const double u = (x - 31.5) / 32, v = (y - 31.5) / 32, z2 = 1 - u * u - v * v;
            const Eigen::Vector3d n = z2 > 0.05 ? Eigen::Vector3d(u, v, std::sqrt(z2)) : Eigen::Vector3d(0, 0, 0);
            normals.at<cv::Vec3f>(y, x) = cv::Vec3f(float(n.x()), float(n.y()), float(n.z()));
            lum.at<float>(y, x) = float(0.8 * (truth.ambient + (1 - truth.ambient) * std::max(0.0, n.dot(truth.direction))));
        }
    const LightEstimate e = estimateLightFromNormals(normals, lum);
    EXPECT_GT(e.light.direction.dot(truth.direction), std::cos(2 * CV_PI / 180));
    EXPECT_NEAR(e.light.ambient, truth.ambient, 0.03);
    EXPECT_THROW(estimateLightFromNormals(normals, cv::Mat(3, 3, CV_32F)), InvalidInputError);
}

TEST(Light, NormalsGiveTheLightInTheirOwnFrameAndNeverBehindTheSurface) {
    // camera-frame normals facing the camera (-z), as render() gives them: the light comes out in
    // that frame (toward the camera, z < 0), so stage_depth_scale sees n . l > 0 on the face
    const Eigen::Vector3d toward = Eigen::Vector3d(-0.35, -0.45, -1.0).normalized();
    cv::Mat normals(64, 64, CV_32FC3), lum(64, 64, CV_32F), rim(64, 64, CV_32F);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const double u = (x - 31.5) / 32, v = (y - 31.5) / 32, z2 = 1 - u * u - v * v;
            const Eigen::Vector3d n = z2 > 0.05 ? Eigen::Vector3d(u, v, -std::sqrt(z2)) : Eigen::Vector3d(0, 0, 0);
            normals.at<cv::Vec3f>(y, x) = cv::Vec3f(float(n.x()), float(n.y()), float(n.z()));
            const double shade = 0.3 + 0.7 * std::max(0.0, n.dot(toward));
            lum.at<float>(y, x) = float(0.8 * shade);
            // a photo whose albedo brightens toward the silhouette (hair, background, a loose fit) under the
            // same light with more ambient: brighter where the normals turn away from the camera
            rim.at<float>(y, x) = float(0.4 * (1.0 + (1.0 - std::abs(n.z()))) * (0.5 + 0.5 * std::max(0.0, n.dot(toward))));
        }
    const LightEstimate e = estimateLightFromNormals(normals, lum);
    EXPECT_GT(e.light.direction.dot(toward), std::cos(2 * CV_PI / 180)) << e.report();
    EXPECT_LT(e.light.direction.z(), 0.0);
    EXPECT_EQ(e.method, "normals");
    // the linear fit of the rim-bright photo points behind the surface (c_z > 0); the estimate must not
    const LightEstimate r = estimateLightFromNormals(normals, rim);
    EXPECT_NE(r.method.find("clamped"), std::string::npos) << r.report();
    EXPECT_LT(r.light.direction.z(), 0.0) << r.report();
    long long lit = 0, all = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
            if (cv::norm(nv) < 0.5) continue;
            ++all;
            lit += Eigen::Vector3d(nv[0], nv[1], nv[2]).dot(r.light.direction) > 0;
        }
    EXPECT_GT(lit, all * 3 / 5) << r.report();
    // ... and still on the light's side of the face: the image-plane azimuth of the true light
    EXPECT_NEAR(std::atan2(r.light.direction.y(), r.light.direction.x()), std::atan2(toward.y(), toward.x()), 0.2)
        << r.report();
    EXPECT_GT(-r.light.direction.z(), std::cos(61 * CV_PI / 180)) << r.report();  // within the 60 deg cone
    EXPECT_GE(r.light.ambient, 0.0);
    EXPECT_LE(r.light.ambient, 0.95);
}

TEST(Light, AGrazingLinearLightIsReplacedByTheClampedSearchInsideTheCone) {
    // a hemisphere facing the camera (-z) whose photo brightens toward one side of the rim
    // (albedo, hair, a loose fit, or a true side light): the linear fit gives a light about 80 deg
    // from the view; a portrait's key light is taken within 60 deg of the mean normal instead
    const double deg = CV_PI / 180;
    const Eigen::Vector3d grazing(-std::sin(80 * deg), 0.0, -std::cos(80 * deg));  // 80 deg from the view
    cv::Mat normals(64, 64, CV_32FC3), side(64, 64, CV_32F);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const double u = (x - 31.5) / 32, v = (y - 31.5) / 32, z2 = 1 - u * u - v * v;
            const Eigen::Vector3d n = z2 > 0.05 ? Eigen::Vector3d(u, v, -std::sqrt(z2)) : Eigen::Vector3d(0, 0, 0);
            normals.at<cv::Vec3f>(y, x) = cv::Vec3f(float(n.x()), float(n.y()), float(n.z()));
            side.at<float>(y, x) = float(0.2 + 0.8 * std::max(0.0, n.dot(grazing)));
        }
    const LightEstimate e = estimateLightFromNormals(normals, side);
    EXPECT_NE(e.method.find("clamped"), std::string::npos) << e.report();
    EXPECT_GT(-e.light.direction.z(), std::cos(61 * CV_PI / 180)) << e.report();  // within the 60 deg cone
    EXPECT_LT(e.light.direction.x(), -0.5) << e.report();                          // on the bright side
}

TEST(Light, GradientSearchFindsTheAzimuth) {
    skin::Light tex;
    const ExemplarSet set = skin::makeExemplarSet(64, 0.25, 11, tex, 3);
    skin::CaseOptions o;
    o.size = 96;
    o.furrows = 8;
    o.jitterDeg = 90;
    o.seed = 8;
    const cv::Mat h = skin::makeHeight(o);
    for (double az : {-60.0, 150.0}) {
        skin::Light l;
        l.azimuthDeg = az;
        const LightEstimate e = estimateLightFromGradients(gradientFromImage(skin::shade(h, 0.25, l)), {}, set);
        const double found = std::atan2(e.light.direction.y(), e.light.direction.x()) * 180 / CV_PI;
        EXPECT_LE(std::fabs(std::remainder(found - az, 360.0)), 30.0) << e.report();
    }
}

TEST(Light, RelitExemplarGradientIsShadedHeightGradient) {
    const Exemplar e = makeExemplar(24, 9, "e");
    const Light l = lightFromAngles(0, 90, 0.2);  // light straight above: shading symmetric in the slope
    const Exemplar r = relightExemplar(e, l);
    EXPECT_EQ(r.name, "e_relit");
    cv::Mat gx, gy;
    sobelGradient(shadeHeight(e.h, e.mmPerPixel, l), gx, gy);
    EXPECT_EQ(cv::norm(r.gx, gx, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(r.h, e.h, cv::NORM_INF), 0.0);
    const cv::Mat flat = shadeHeight(cv::Mat::zeros(8, 8, CV_32F), 0.25, l);
    EXPECT_NEAR(flat.at<float>(4, 4), 1.0f, 1e-6);  // facing the light: ambient + diffuse = 1
}

TEST(Synthesize, RunUnderALightReformsTheRelitGradients) {
    const SmallCase c = smallCase();
    SynthOptions o;  // relit, no light given: each run names its light
    const Light a = lightFromAngles(-60, 45), b = lightFromAngles(30, 60, 0.25);
    const cv::Mat photo = gradientFromImage(shadeHeight(c.truth, 0.25, b));
    Synthesizer s(c.set, o);
    const SynthResult underA = s.run(photo, {}, a);
    const SynthResult underB = s.run(photo, {}, b);  // light changed: gradients re-formed in place
    EXPECT_EQ(underB.light.method, "given");
    EXPECT_GT(cv::norm(underA.height, underB.height, cv::NORM_INF), 0.0);
    SynthOptions fresh = o;
    fresh.hasLight = true;
    fresh.light = b;
    const SynthResult direct = synthesize(photo, {}, c.set, fresh);
    EXPECT_EQ(cv::norm(direct.height, underB.height, cv::NORM_INF), 0.0) << "the light before must leave no trace";
    // The linear re-forming (no attached shadow at 60 deg over these slopes) against the
    // direct relighting of every exemplar (shadeHeight + Sobel), with the engine's own
    // post-steps off so that only the exemplar gradients differ; and a grazing light
    // (8 deg), under which furrow walls face away: those exemplars take the direct way.
    for (const Light& l : {b, lightFromAngles(120, 8, 0.3)}) {
        SynthOptions plain = o;
        plain.restoreSpread = false;
        plain.fitGradients = false;
        const cv::Mat g = gradientFromImage(shadeHeight(c.truth, 0.25, l));
        Synthesizer relit(c.set, plain);
        const SynthResult viaBasis = relit.run(g, {}, l);
        plain.exemplarGradients = ExemplarGradients::Texture;
        const SynthResult viaSet = synthesize(g, {}, relightExemplarSet(c.set, l), plain);
        EXPECT_GT(skin::score(viaBasis.height, viaSet.height).correlation, 0.999) << l.direction.transpose();
        const double same = cv::countNonZero(viaBasis.matchExemplar == viaSet.matchExemplar) / double(g.total());
        EXPECT_GT(same, 0.98) << l.direction.transpose();
    }
    // a light only means something to a relit synthesizer, and must be a light
    SynthOptions tex = o;
    tex.exemplarGradients = ExemplarGradients::Texture;
    Synthesizer texture(c.set, tex);
    EXPECT_THROW(texture.run(photo, {}, a), InvalidInputError);
    Light bad = a;
    bad.direction.setZero();
    EXPECT_THROW(s.run(photo, {}, bad), InvalidInputError);
    bad = a;
    bad.ambient = 1.0;
    EXPECT_THROW(s.run(photo, {}, bad), InvalidInputError);
}

TEST(Synthesize, KnnTablesAreCachedBesideTheSet) {
    SmallCase c = smallCase();
    const auto dir = test::tempDir("knncache");
    c.set.save(dir.string());
    const ExemplarSet set = ExemplarSet::load(dir.string());
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Texture;
    const SynthResult a = synthesize(c.gradient, {}, set, o);
    int caches = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir))
        caches += entry.path().filename().string().rfind("cache_knn_", 0) == 0;
    EXPECT_EQ(caches, 2) << "one table per pyramid level";
    const SynthResult b = synthesize(c.gradient, {}, set, o);  // loads the tables
    EXPECT_EQ(cv::norm(a.height, b.height, cv::NORM_INF), 0.0);
    std::filesystem::remove_all(dir);
}

TEST(Synthesize, ResamplesInputToTheExemplarPitch) {
    SmallCase c = smallCase();
    for (auto& x : c.set.exemplars) sobelGradient(x.h, x.gx, x.gy);  // height-gradient exemplars
    const Exemplar& e = c.set.exemplars[0];
    // the exemplar's own height seen at half the resolution (0.5 mm/px)
    cv::Mat hSmall, gx, gy, g;
    cv::resize(e.h, hSmall, cv::Size(20, 20), 0, 0, cv::INTER_AREA);
    sobelGradient(hSmall, gx, gy);
    cv::merge(std::vector<cv::Mat>{gx, gy}, g);
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Texture;
    o.inputMmPerPixel = 0.5;
    const SynthResult r = synthesize(g, {}, c.set, o);
    ASSERT_EQ(r.height.size(), g.size());
    EXPECT_GT(skin::score(r.height, hSmall).correlation, 0.8);
}

TEST(SynthCli, HeightExrAndPreviewFromGradientExr) {
    const std::string tool = test::toolPath("wrinkle-synth");
    if (!std::filesystem::exists(tool)) GTEST_SKIP() << "wrinkle-synth not built";
    SmallCase c = smallCase();
    const auto dir = test::tempDir("synthcli");
    c.set.save((dir / "set").string());
    std::vector<cv::Mat> p;
    cv::split(c.gradient, p);
    ExrImage in;
    in.add("gx", p[0]);
    in.add("gy", p[1]);
    writeExr((dir / "undeclared.exr").string(), in);
    in.attributes[kGradientKindAttribute] = "luminance";  // a photo's gradient, declared
    writeExr((dir / "g.exr").string(), in);
    const std::string base = tool + " synth --input " + (dir / "g.exr").string() + " --exemplars " + (dir / "set").string();
    const int rc = std::system((base + " --out " + (dir / "h.exr").string() + " --preview " + (dir / "p.png").string() +
                                " --gradients texture > /dev/null").c_str());
    ASSERT_EQ(rc, 0);
    const ExrImage h = readExr((dir / "h.exr").string(), {"h"});
    EXPECT_EQ(h.width(), 48);
    EXPECT_TRUE(std::filesystem::exists(dir / "p.png"));
    // the CLI is the library call with the per-input defaults
    const SynthOptions o = recommendedSynthOptions(GradientKind::Luminance, c.set, false, ExemplarGradients::Texture);
    EXPECT_TRUE(o.fitOperator);
    const SynthResult r = synthesize(c.gradient, {}, c.set, o);
    EXPECT_EQ(cv::norm(h.channel("h"), r.height, cv::NORM_INF), 0.0);
    // bad input: missing exemplar folder -> I/O exit code, nothing written
    const int bad = std::system((tool + " synth --input " + (dir / "g.exr").string() + " --exemplars " + (dir / "nope").string() +
                                 " --out " + (dir / "x.exr").string() + " 2> /dev/null").c_str());
    EXPECT_EQ(WEXITSTATUS(bad), 3);
    EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
    // an EXR that does not say what it is: invalid input (exit 2) naming the file and the flag,
    // unless --input-kind says it; a contradicting --input-kind is refused too
    const std::string undeclared = tool + " synth --input " + (dir / "undeclared.exr").string() + " --exemplars " +
                                   (dir / "set").string() + " --out " + (dir / "u.exr").string() + " --gradients texture";
    const int und = std::system((undeclared + " > /dev/null 2> " + (dir / "err.txt").string()).c_str());
    EXPECT_EQ(WEXITSTATUS(und), 2);
    const std::string err = readAll(dir / "err.txt");
    EXPECT_NE(err.find("undeclared.exr"), std::string::npos) << err;
    EXPECT_NE(err.find("--input-kind"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "u.exr"));
    ASSERT_EQ(WEXITSTATUS(std::system((undeclared + " --input-kind photo > /dev/null").c_str())), 0);
    EXPECT_EQ(cv::norm(readExr((dir / "u.exr").string()).channel("h"), r.height, cv::NORM_INF), 0.0);
    const int clash = std::system((base + " --out " + (dir / "c.exr").string() + " --input-kind height-sobel 2> /dev/null").c_str());
    EXPECT_EQ(WEXITSTATUS(clash), 2);
    std::filesystem::remove_all(dir);
}

TEST(SynthCli, FacelabPatchGradientIsDeclaredAndRunsWithoutInputKind) {
    // facelab patch's gradient.exr is a slope (mm per mm): tagged slope-central with its pitch,
    // wrinkle-synth synth takes it without --input-kind, as the same gradient in mm per pixel
    const std::string synth = test::toolPath("wrinkle-synth"), facelab = test::toolPath("facelab");
    if (!std::filesystem::exists(synth) || !std::filesystem::exists(facelab)) GTEST_SKIP() << "tools not built";
    const auto dir = test::tempDir("synthpatch");
    const std::string d = dir.string();
    ASSERT_EQ(std::system((facelab + " patch --size 64 --mm-per-pixel 0.5 -o " + d + "/patch > /dev/null").c_str()), 0);
    const ExrImage g = readExr(d + "/patch/gradient.exr", {"gx", "gy"});
    EXPECT_EQ(g.attributes.at(kGradientKindAttribute), "slope-central");
    EXPECT_EQ(g.attributes.at(kMmPerPixelAttribute), "0.5");
    SmallCase c = smallCase();
    for (Exemplar& e : c.set.exemplars) e.mmPerPixel = 0.5;  // the patch's pitch: no resampling
    c.set.save(d + "/set");
    const std::string run = synth + " synth --exemplars " + d + "/set --report " + d + "/r.json --input ";
    ASSERT_EQ(WEXITSTATUS(std::system((run + d + "/patch/gradient.exr -o " + d + "/a.exr > /dev/null").c_str())), 0);
    EXPECT_EQ(readJson(d + "/r.json").at("inputKind"), "slope-central");
    ExrImage px;  // the same gradient in mm per pixel
    px.add("gx", g.channel("gx") * 0.5);
    px.add("gy", g.channel("gy") * 0.5);
    px.attributes[kGradientKindAttribute] = "height-central";
    writeExr(d + "/px.exr", px);
    ASSERT_EQ(WEXITSTATUS(std::system((run + d + "/px.exr -o " + d + "/b.exr > /dev/null").c_str())), 0);
    EXPECT_EQ(cv::norm(readExr(d + "/a.exr").channel("h"), readExr(d + "/b.exr").channel("h"), cv::NORM_INF), 0.0);
    ExrImage bad = g;  // a pitch that is not a number: invalid input naming the file
    bad.attributes[kMmPerPixelAttribute] = "quarter";
    writeExr(d + "/bad.exr", bad);
    const int rc = std::system((run + d + "/bad.exr -o " + d + "/c.exr > /dev/null 2> " + d + "/err.txt").c_str());
    EXPECT_EQ(WEXITSTATUS(rc), 2);
    EXPECT_NE(readAll(dir / "err.txt").find("bad.exr"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir / "c.exr"));
    std::filesystem::remove_all(dir);
}

TEST(GradientKind, NamesRoundTripAndBadNamesAreErrors) {
    for (GradientKind k : {GradientKind::Luminance, GradientKind::HeightSobel, GradientKind::HeightCentral,
                           GradientKind::SlopeCentral})
        EXPECT_EQ(parseGradientKind(toString(k), "test"), k);
    EXPECT_TRUE(isHeightKind(GradientKind::SlopeCentral));
    EXPECT_EQ(parseGradientKind("photo", "test"), GradientKind::Luminance);
    EXPECT_THROW(parseGradientKind("sobel", "test"), InvalidInputError);
    EXPECT_TRUE(isHeightKind(GradientKind::HeightCentral));
    EXPECT_FALSE(isHeightKind(GradientKind::Luminance));
}

TEST(GradientKind, CentralDifferencesConvertToSobelValues) {
    const cv::Mat h = makeExemplar(40, 3, "h").h;
    cv::Mat cx, cy, sx, sy;
    heightGradient(h, GradientKind::HeightCentral, cx, cy);
    sobelGradient(h, sx, sy);
    cv::Mat c;
    cv::merge(std::vector<cv::Mat>{cx, cy}, c);
    EXPECT_GT(cv::norm(c, cv::NORM_INF), 0.01);
    std::vector<cv::Mat> e;
    cv::split(sobelEquivalent(c, GradientKind::HeightCentral), e);
    const cv::Rect inner(1, 1, 38, 38);  // the borders differ (one-sided vs replicated)
    EXPECT_LT(cv::norm(e[0](inner), sx(inner), cv::NORM_INF), 1e-5);
    EXPECT_LT(cv::norm(e[1](inner), sy(inner), cv::NORM_INF), 1e-5);
    // and central differences are not Sobel's values themselves
    EXPECT_GT(cv::norm(cx(inner), sx(inner), cv::NORM_INF), 1e-3);
}

TEST(Synthesize, OperatorRelightReformsRotatedCopiesUnderTheCropsLight) {
    // a 64^2 photo under the crop's light against the crop at 0, 45, 90, 135 deg: the copies'
    // own textures carry rotated lights; re-formed through the operator fitted to the unrotated
    // crop they match the photo better, and the caller's set is left as it was
    skin::Light light;
    const ExemplarSet set = skin::makeExemplarSet(48, 0.25, 11, light, 4);
    ASSERT_FALSE(set.texturesShareOneLight());
    const cv::Mat before = set.exemplars[1].gx.clone();
    double plain = 0, relit = 0;
    for (unsigned seed : {21u, 22u, 23u}) {
        skin::CaseOptions co;
        co.size = 64;
        co.furrows = 5;
        co.orientationDeg = 60;
        co.seed = seed;
        const cv::Mat truth = skin::makeHeight(co);
        const cv::Mat g = gradientFromImage(skin::shade(truth, 0.25, light, {0.5, 0.6, 0.8}, 0.8));
        SynthOptions o;
        o.exemplarGradients = ExemplarGradients::Texture;
        o.pyramidLevels = 1;
        o.emIterations = 0;
        o.enrichmentK = 0;
        o.cacheKnn = false;
        plain += skin::score(synthesize(g, {}, set, o).height, truth).correlation / 3;
        o.operatorRelight = true;
        const SynthResult r = synthesize(g, {}, set, o);
        EXPECT_EQ(r.route, "texture");
        EXPECT_TRUE(r.operatorRelit);
        relit += skin::score(r.height, truth).correlation / 3;
    }
    EXPECT_GT(relit, plain + 0.2) << "operator relight " << relit << " vs the copies' own textures " << plain;
    EXPECT_EQ(cv::norm(set.exemplars[1].gx, before, cv::NORM_INF), 0.0);
}

TEST(GradientKind, SlopesBecomeHeightGradientsWithThePitch) {
    // a slope (mm per mm) is the mm-per-pixel gradient divided by the pitch: converted with
    // the input's pitch it gives the same Sobel values and the same synthesis
    const SmallCase c = smallCase();
    cv::Mat cx, cy, central, slope;
    heightGradient(c.truth, GradientKind::HeightCentral, cx, cy);
    cv::merge(std::vector<cv::Mat>{cx, cy}, central);
    slope = central / 0.25;  // the exemplars' pitch (a power of two: exact)
    EXPECT_EQ(cv::norm(sobelEquivalent(slope, GradientKind::SlopeCentral, 0.25),
                       sobelEquivalent(central, GradientKind::HeightCentral), cv::NORM_INF), 0.0);
    EXPECT_THROW(sobelEquivalent(slope, GradientKind::SlopeCentral, 0.0), InvalidInputError);  // no pitch
    SynthOptions o;
    o.inputKind = GradientKind::HeightCentral;
    const SynthResult a = synthesize(central, {}, c.set, o);
    o.inputKind = GradientKind::SlopeCentral;  // pitch 0: the exemplars' 0.25 mm/px
    const SynthResult b = synthesize(slope, {}, c.set, o);
    EXPECT_EQ(b.route, "height-gradient");
    EXPECT_EQ(cv::norm(a.height, b.height, cv::NORM_INF), 0.0);
    // taken as mm per pixel the slope is 4x too steep: 4x deeper heights
    o.inputKind = GradientKind::HeightCentral;
    const SynthResult wrong = synthesize(slope, {}, c.set, o);
    cv::Scalar m, sa, sw;
    cv::meanStdDev(a.height, m, sa);
    cv::meanStdDev(wrong.height, m, sw);
    EXPECT_GT(sw[0], 2.5 * sa[0]);
}

TEST(GradientKind, DeclaredInExrAttributeAndManifest) {
    const auto dir = test::tempDir("gkind");
    ExrImage img;
    img.add("gx", cv::Mat::zeros(4, 4, CV_32F));
    img.attributes[kGradientKindAttribute] = "height-central";
    writeExr((dir / "g.exr").string(), img);
    EXPECT_EQ(readExr((dir / "g.exr").string()).attributes.at(kGradientKindAttribute), "height-central");
    ExemplarSet set;
    set.exemplars.push_back(makeExemplar(24, 1, "a"));
    set.gradientKind = GradientKind::HeightSobel;
    set.save((dir / "set").string());
    EXPECT_EQ(ExemplarSet::load((dir / "set").string()).gradientKind, GradientKind::HeightSobel);
    set.gradientKind = GradientKind::Unknown;  // not declared: no field, read back as unknown
    set.save((dir / "set2").string());
    EXPECT_EQ(ExemplarSet::load((dir / "set2").string()).gradientKind, GradientKind::Unknown);
    std::string m = readAll(dir / "set" / "manifest.json");
    m.replace(m.find("height-sobel"), 12, "heightsobel!");
    std::ofstream((dir / "set" / "manifest.json").string(), std::ios::trunc) << m;
    try {
        ExemplarSet::load((dir / "set").string());
        ADD_FAILURE() << "a bad gradientKind was accepted";
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos) << e.what();
    }
    std::filesystem::remove_all(dir);
}

TEST(Synthesize, HeightGradientInputTakesTheHeightRouteWithATextureSet) {
    // a texture (luminance) set and a height-gradient input as central differences: the
    // route follows the input's kind, matching the exemplars' own height gradients
    const SmallCase c = smallCase();
    cv::Mat gx, gy, g;
    heightGradient(c.truth, GradientKind::HeightCentral, gx, gy);
    cv::merge(std::vector<cv::Mat>{gx, gy}, g);
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Auto;
    o.inputKind = GradientKind::HeightCentral;
    const SynthResult h = synthesize(g, {}, c.set, o);
    EXPECT_EQ(h.route, "height-gradient");
    EXPECT_FALSE(h.relit);
    SynthOptions undeclared;  // the old default: the photo route under a light estimated from a height gradient
    undeclared.exemplarGradients = ExemplarGradients::Relit;
    const SynthResult u = synthesize(g, {}, c.set, undeclared);
    const double ch = skin::score(h.height, c.truth).correlation, cu = skin::score(u.height, c.truth).correlation;
    EXPECT_GT(ch, 0.9);
    EXPECT_GT(ch, cu + 0.1) << "height route " << ch << " vs photo route " << cu;
}

TEST(Synthesize, AutoRouteFollowsTheSetAndTheLight) {
    const SmallCase c = smallCase();
    SynthOptions o;
    o.exemplarGradients = ExemplarGradients::Auto;
    o.inputKind = GradientKind::Luminance;
    o.lightSearch.maxSide = 48;
    // the small set is one crop at 0, 60, 120 deg: its textures carry three lights -> relit,
    // or the texture route with the copies re-formed through the crop's operator
    EXPECT_FALSE(c.set.texturesShareOneLight());
    EXPECT_EQ(autoExemplarGradients(c.set, false), ExemplarGradients::Relit);
    EXPECT_EQ(autoExemplarGradients(c.set, false, true), ExemplarGradients::Texture);
    EXPECT_EQ(synthesize(c.gradient, {}, c.set, o).route, "relit");
    const SynthOptions cli = recommendedSynthOptions(GradientKind::Luminance, c.set, false);
    EXPECT_TRUE(cli.operatorRelight);
    EXPECT_TRUE(cli.fitOperator);
    EXPECT_EQ(synthesize(c.gradient, {}, c.set, [&] { SynthOptions q = cli; q.lightSearch.maxSide = 48; return q; }()).route,
              "texture");
    EXPECT_FALSE(recommendedSynthOptions(GradientKind::Luminance, c.set, false, ExemplarGradients::Texture).operatorRelight);
    const SynthOptions relitPreset =
        recommendedSynthOptions(GradientKind::Luminance, c.set, false, ExemplarGradients::Relit);
    EXPECT_FALSE(relitPreset.fitOperator);
    EXPECT_EQ(relitPreset.enrichmentK, 0);
    ExemplarSet one = c.set;  // one light in every texture (no rotated copies): the texture route
    for (Exemplar& e : one.exemplars) e.rotationDeg = 0;
    EXPECT_TRUE(one.texturesShareOneLight());
    EXPECT_EQ(autoExemplarGradients(one, false), ExemplarGradients::Texture);
    EXPECT_EQ(autoExemplarGradients(one, true), ExemplarGradients::Relit);
    EXPECT_TRUE(recommendedSynthOptions(GradientKind::Luminance, one, false).fitOperator);
    EXPECT_EQ(synthesize(c.gradient, {}, one, o).route, "texture");
    const ExemplarSet relit = relightExemplarSet(c.set, Light{});  // rotated, but relit under one light
    EXPECT_TRUE(relit.texturesShareOneLight());
    o.hasLight = true;
    EXPECT_EQ(synthesize(c.gradient, {}, c.set, o).route, "relit");    // a given light
    o.hasLight = false;
    ExemplarSet heights = c.set;
    for (Exemplar& e : heights.exemplars) sobelGradient(e.h, e.gx, e.gy);
    heights.gradientKind = GradientKind::HeightSobel;
    EXPECT_EQ(synthesize(c.gradient, {}, heights, o).route, "relit");  // a height-only set: relit, estimated light
    o.exemplarGradients = ExemplarGradients::Texture;  // a photo against a height set's own gradients: refused
    EXPECT_THROW(synthesize(c.gradient, {}, heights, o), InvalidInputError);
}

namespace {
/// Furrow-like dark lines at `deg` to the x axis (profile exp(-d^2 / 2 1.5^2), every 12 px) on 0.6.
cv::Mat obliqueLines(int size, double deg) {
    cv::Mat img(size, size, CV_32F);
    const double c = std::cos(deg * M_PI / 180), s = std::sin(deg * M_PI / 180);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const double d = std::fmod(std::abs(-s * x + c * y) + 1000 * 12, 12.0) - 6.0;  // distance across the lines
            img.at<float>(y, x) = float(0.6 - 0.2 * std::exp(-d * d / (2 * 1.5 * 1.5)));
        }
    return img;
}
}  // namespace

TEST(LineDirections, TangentRunsAlongTheLinesAndNoiseHasNoCoherence) {
    const cv::Mat img = obliqueLines(96, 30.0);
    const cv::Mat dir = lineDirections(img, 1.0, 3.0);
    ASSERT_EQ(dir.type(), CV_32FC3);
    double meanAbsDot = 0, meanCoherence = 0;
    int n = 0;
    for (int y = 16; y < 80; ++y)
        for (int x = 16; x < 80; ++x) {
            const cv::Vec3f t = dir.at<cv::Vec3f>(y, x);
            EXPECT_NEAR(t[0] * t[0] + t[1] * t[1], 1.0, 1e-4);
            meanAbsDot += std::abs(t[0] * std::cos(M_PI / 6) + t[1] * std::sin(M_PI / 6));
            meanCoherence += t[2];
            ++n;
        }
    EXPECT_GT(meanAbsDot / n, 0.98);
    EXPECT_GT(meanCoherence / n, 0.7);
    // white noise has no direction
    cv::Mat noise(96, 96, CV_32F);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::NORMAL, 0.5, 0.05);
    EXPECT_LT(cv::mean(lineDirections(noise, 1.0, 3.0))[2], 0.2);
    EXPECT_THROW(lineDirections(cv::Mat(), 1.0, 3.0), InvalidInputError);
    EXPECT_THROW(lineDirections(img, 1.0, 0.0), InvalidInputError);
    cv::Mat u8;
    img.convertTo(u8, CV_8U, 255);
    EXPECT_THROW(lineDirections(u8, 1.0, 3.0), InvalidInputError);
}

TEST(LineDirections, SmoothingAlongTheLinesTakesNoiseOutAndKeepsTheProfile) {
    // noisy lines: smoothing along them leaves the clean image nearer than the noisy one and
    // than an isotropic Gaussian of the same sigma, which blurs the profile across the lines
    const cv::Mat clean = obliqueLines(128, -20.0);
    cv::Mat noisy(clean.size(), CV_32F);
    cv::RNG rng(3);
    rng.fill(noisy, cv::RNG::NORMAL, 0.0, 0.04);
    noisy += clean;
    const double sigma = 3.0;
    const cv::Mat before = noisy.clone();
    const cv::Mat along = smoothAlongLines(noisy, lineDirections(noisy, 1.5, 3.0), sigma);
    EXPECT_EQ(cv::norm(noisy, before, cv::NORM_INF), 0.0);  // the input is left as it is
    cv::Mat iso;
    cv::GaussianBlur(noisy, iso, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
    const cv::Rect inner(16, 16, 96, 96);
    auto err = [&](const cv::Mat& a) { return cv::norm(a(inner) - clean(inner)) / std::sqrt(double(inner.area())); };
    EXPECT_LT(err(along), 0.5 * err(noisy)) << err(along) << " vs noisy " << err(noisy);
    EXPECT_LT(err(along), 0.7 * err(iso)) << err(along) << " vs isotropic " << err(iso);
    // 8-bit colour in, 8-bit colour out; a flat image and a small sigma change nothing
    cv::Mat bgr(32, 32, CV_8UC3, cv::Scalar(10, 120, 200));
    const cv::Mat flatDir = lineDirections(cv::Mat(32, 32, CV_32F, cv::Scalar(0.5)), 1.0, 2.0);
    const cv::Mat out = smoothAlongLines(bgr, flatDir, 2.0);
    ASSERT_EQ(out.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(out, bgr, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(smoothAlongLines(noisy, lineDirections(noisy, 1.5, 3.0), 0.1), noisy, cv::NORM_INF), 0.0);
    EXPECT_THROW(smoothAlongLines(noisy, flatDir, 2.0), InvalidInputError);  // size mismatch
    EXPECT_THROW(smoothAlongLines(cv::Mat(8, 8, CV_16U, cv::Scalar(0)), cv::Mat(8, 8, CV_32FC3), 2.0), InvalidInputError);
}
