/// \file blendshape/rig_builder.hpp
/// Personalized blendshape rig construction from RGB-D captures (paper section
/// 4): one capture folder per held expression (the user turns the head slightly;
/// the first frame is frontal), fused (scan_fusion.hpp), the neutral fitted to
/// the template (expression_fit.hpp), every other expression warped from it, all
/// in the template's topology, units and frame (y up, z out of the face).
///
/// Captures folder: CAPTURES/<name>/ is any source openSource() reads (a TUM
/// RGB-D folder, "images:" layout); <name> is the expression name; "neutral" is
/// required. Optional 2D landmarks of the frontal frame: CAPTURES/<name>/landmarks.csv
/// (facelab: "timestamp,x0,y0,visible0,..." per frame) or landmarks.json
/// (detect/landmarks.hpp JSON form).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "wrinkle/blendshape/expression_fit.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/rig_template.hpp"
#include "wrinkle/blendshape/scan_fusion.hpp"
#include "wrinkle/capture/frame.hpp"
#include "wrinkle/progress.hpp"

namespace wrinkle {
/// Options of buildRig(): which captures, and the fusion / fit options of each stage.
struct RigBuildOptions {
    std::string templateSpec = "builtin";   ///< loadRigTemplate() spec (when no template is passed in)
    std::vector<std::string> expressions;   ///< capture folders to use besides the neutral (empty = all, sorted)
    std::string neutralName = "neutral";
    int maxFramesPerCapture = 0;            ///< 0 = every frame of a capture
    ScanFusionOptions fusion;
    NeutralFitOptions neutral;
    ExpressionFitOptions expression;
    /// Also add every template shape that no capture gives (by name, and not part of a
    /// captured recipe such as "smile" = mouthSmile_L + mouthSmile_R, templateDelta()) as
    /// the template's delta carried over to the fitted neutral (the template's shapes
    /// are in its own frame, like the fitted neutral). The paper builds only the captured
    /// expressions; a real performance moves most shapes at once (issue 19), and a rig
    /// without them leaves that motion unexplained. Measured with track_bench --real
    /// --real-pipeline 20 (ICT template, 20 captured shapes of a random ICT person): see
    /// README "Tracking".
    bool addTemplateShapes = false;
};

/// What happened to one capture.
struct CaptureBuildReport {
    std::string name, source;
    bool used = false;
    std::string skippedReason;              ///< why it is not in the rig (empty when used)
    int frames = 0, framesUsed = 0;
    std::vector<std::string> frameProblems; ///< skipped frames, from the source and the fusion
    double fusionSeconds = 0;               ///< ICP registration + merge
    double fitSeconds = 0;                  ///< template / expression fit
    std::string fusionReport, fitReport;
};
/// What a rig shape's capture saw from the front: the frontal colour image and
/// the camera that maps the fitted shape into it (x_camera = worldToCamera *
/// (metresPerUnit * x_rig), ImageMapping::throughCamera), for wrinkle synthesis.
struct FrontalView {
    cv::Mat rgb;                            ///< CV_8UC3 BGR frontal frame (empty for depth-only sources)
    Camera camera;                          ///< frontal intrinsics + the fit's head pose
    bool captured = true;                   ///< false: a template shape (addTemplateShapes), no capture saw it
};
/// What buildRig() returns: the rig, its provenance record and per-capture reports.
struct RigBuildResult {
    Rig rig;                                ///< neutral + deltas, template topology/units/frame
    RigFolderInfo info;                     ///< sources + build record (for writeRigFolder)
    NeutralFitResult neutralFit;
    std::vector<ExpressionFitResult> expressionFits;  ///< per captured rig shape (the first ones, rig.names order)
    int templateShapes = 0;                 ///< shapes added from the template (addTemplateShapes), after the captured ones
    std::vector<FrontalView> views;                   ///< per rig shape (rig.names order)
    std::vector<CaptureBuildReport> captures;         ///< neutral first, then every capture tried
    std::vector<std::string> skipped;       ///< "name: reason" per capture left out
    double seconds = 0;
    std::string report() const;             ///< one line
    nlohmann::json toJson() const;          ///< per-capture record
};

/// Reads every frame of one capture (openSource(dir)), at most maxFrames (0 = all),
/// and attaches the frontal landmarks of landmarks.csv / landmarks.json when present.
/// Throws IoError / InvalidInputError when the folder is not a readable source.
std::vector<Frame> readCapture(const std::string& dir, int maxFrames = 0);

/// Appends to `built` (rig, info.sources = "template:<name>", views with captured = false,
/// templateShapes) every shape of `templ` that no capture gave: one is given when a rig
/// shape has its name, or a rig shape is a paper recipe that is not a template shape
/// (templateDelta(), e.g. "smile") and mixes it with weight >= 0.8 (smile: mouthSmile_L
/// and _R; grin's 0.5 lip parts stay). Each is the template's delta unchanged, on the
/// fitted neutral (same frame). Returns how many were added.
int addTemplateShapes(const RigTemplate& templ, RigBuildResult& built);

/// Builds the rig. Captures that cannot be used (no frames, no usable depth, fit
/// failure) are skipped and listed; throws InvalidInputError naming the folder
/// when the captures folder or its neutral is missing or unusable.
RigBuildResult buildRig(const RigTemplate& templ, const std::string& capturesDir, const RigBuildOptions& options = {},
                        const ProgressCallback& progress = {});
/// Same, loading options.templateSpec.
RigBuildResult buildRig(const std::string& capturesDir, const RigBuildOptions& options = {},
                        const ProgressCallback& progress = {});

}  // namespace wrinkle
