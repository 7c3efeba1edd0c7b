// Tracking with a rig built by the pipeline from rendered captures (see
// track_pipeline_case.hpp); track_bench --pipeline runs the same case larger.
#include <gtest/gtest.h>

#include "track_pipeline_case.hpp"

using namespace wrinkle;

TEST(TrackerPipelineRig, RigBuiltFromRenderedCapturesTracksTheTruePerson) {
    // Measured (81x67 grid, 1 scan frame per view, 60 frames, 5 of 5 shapes moving):
    // true rig 0.043 / 1.00 mm, built rig 0.046 / 1.08 mm, template rig 0.063 / 2.79 mm.
    const test::PipelineRigResult r = test::runPipelineRigCase({});
    ASSERT_TRUE(r.built) << r.buildReport;
    EXPECT_EQ(r.truth.flagged, 0);
    EXPECT_EQ(r.pipeline.flagged, 0);
    EXPECT_LT(r.pipeline.weightMae, 0.08);
    EXPECT_LT(r.pipeline.vertexMm, 1.5);
    // Close to tracking with the exact rig, far better than the non-personal template.
    EXPECT_LT(r.pipeline.weightMae, r.truth.weightMae + 0.02);
    EXPECT_LT(r.pipeline.vertexMm, r.truth.vertexMm + 0.4);
    EXPECT_LT(r.pipeline.vertexMm, 0.6 * r.templ.vertexMm);
}
