// Relighting and gradients never write into the caller's planes: Exemplar copies
// are shallow (cv::Mat headers share data), and a relit copy once overwrote the
// gradient channels of the set it was made from.
#include <gtest/gtest.h>

#include "bench/synth_skin_cases.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/light.hpp"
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
