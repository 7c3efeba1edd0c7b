/// \file blendshape/expression_fit.hpp
/// The two fits of rig construction (paper section 4): the neutral (template +
/// identity modes fitted to the neutral scan, then refined) and each expression
/// (the fitted neutral warped onto the expression's scan so that all expressions
/// share the neutral's topology). An expression starts either from the neutral
/// itself (pure non-rigid warp, the paper's route) or from the template's delta
/// for that expression carried over to the fitted identity; then the template's
/// expression deltas are fitted linearly (with the head pose), then cluster-rigid
/// non-rigid registration (registration/nonrigid_registration.hpp, with landmarks)
/// and a smoothed normal refinement bring it onto the scan.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "wrinkle/blendshape/rig_template.hpp"
#include "wrinkle/blendshape/template_fit.hpp"
#include "wrinkle/registration/nonrigid_registration.hpp"

namespace wrinkle {
/// Options of fitNeutral(): the template neutral fitted to the fused neutral scan (paper 4).
struct NeutralFitOptions {
    ModelFitOptions rigid{6, 12.0, 50.0, 0.5, 1e-4, -1e9, 1e9, true, 3000};  ///< pose-only rounds
    ModelFitOptions identity{10, 8.0, 50.0, 0.5, 1e-4, -1e9, 1e9, true, 4000}; ///< identity + pose rounds
    bool useIdentityModes = true;    ///< fit the template's identity modes when it has some
    bool scaleModes = true;          ///< templates without identity modes: fit x/y/z scale about the centroid instead
    bool nonrigid = false;           ///< cluster-rigid registration (with landmarks) after the model fit
    NonrigidRegistrationOptions registration;  ///< sharedConnectivity is forced off
    double registrationMaxDistanceMm = 10.0;   ///< vertices farther from the scan stay out of the registration
    bool refine = true;              ///< normal refinement after the model fit
    NormalRefineOptions refinement;
};
/// What fitNeutral() returns: the user's neutral in template topology and the fit's residuals (mm).
struct NeutralFitResult {
    FaceMesh neutral;                ///< fitted neutral, template topology, units and frame
    Pose pose = Pose::Identity();    ///< x_camera = pose * (metresPerUnit * x_template), frontal neutral camera
    Eigen::VectorXd identity;        ///< identity coefficients (empty without modes)
    double rigidRmsMm = 0, modelRmsMm = 0, registrationRmsMm = 0, refineOffsetMm = 0;
    bool usedLandmarks = false;
    std::string report() const;
};

/// Fits the template to the neutral scan. Throws InvalidInputError when the
/// template's units are unknown or the scan gives too few correspondences
/// (SolverError-free: a poor fit is reported by its rms).
NeutralFitResult fitNeutral(const RigTemplate& templ, const ScanTarget& scan, const NeutralFitOptions& options = {});
/// Where an expression fit starts (paper 4: warp of the neutral; or the template delta).
enum class ExpressionInit {
    Neutral,        ///< start from the fitted neutral (pure non-rigid warp)
    TemplateDelta,  ///< start from neutral + the template's delta for this expression
};
/// Options of fitExpression(): one fused expression scan -> that expression in template topology.
struct ExpressionFitOptions {
    ExpressionInit init = ExpressionInit::TemplateDelta;
    bool fitTemplateWeights = true;  ///< linear fit of all template deltas (+ pose) before the non-rigid stages
    /// Coefficients relative to the start. The Tikhonov weight (0.3) keeps them near the
    /// start unless the scan clearly asks otherwise: the point-to-plane data term does
    /// not see motion along the surface, so with a weak prior (it was 2e-3) the fit
    /// "explains" the neutral's misfit and sensor noise with large pairs of shapes that
    /// the capture does not show (ICT chinRaiser: mouthPucker -1, mouthRollUpper -1,
    /// mouthFunnel +0.87, eyeLookIn/Out -1), which slides the lips and eyelids (chinRaiser
    /// 1.21 mm mean error). Measured with rig_bench on ICT people whose expressions are
    /// 0.7, 1.0 and 1.3 x the template's: 0.3 beats 2e-3 and 0.1 on all three, while
    /// a very strong prior (100, no adaptation) fails the 0.7 x person.
    ModelFitOptions weights{8, 8.0, 50.0, 1.0, 0.3, -1.0, 1.0, true, 4000};
    bool nonrigid = false;           ///< cluster-rigid registration onto the scan (always on for init = Neutral)
    NonrigidRegistrationOptions registration;  ///< sharedConnectivity is forced off
    double registrationMaxDistanceMm = 10.0;   ///< vertices farther from the scan stay out of the registration
    bool refine = true;              ///< normal refinement at the end
    /// The refinement takes offsets only at vertices facing the capture camera within 60 deg
    /// (NormalRefineOptions::minViewCos 0.5). Without the gate the grazing and back-facing
    /// vertices (jaw sides, under the chin, inner lip and lid rims) matched the fused scan's
    /// silhouette, its noisiest part: on track_bench --real --real-pipeline 20 (seed 7) the
    /// captured deltas' error on vertices facing away from the camera was 0.96 mm against
    /// 0.66 without refinement (0.66 with the gate), and the tracking error 1.54 mm against
    /// 1.39 with the gate; rig_bench's shapes all improve with it (README "face-track build-rig").
    NormalRefineOptions refinement{3, 6.0, 3.0, 45.0, 12, 0.5, 0.5};
};
/// What fitExpression() returns: the expression mesh, its delta and the fit's residuals (mm).
struct ExpressionFitResult {
    Eigen::MatrixX3d vertices;       ///< expression, template topology, units and frame
    Pose pose = Pose::Identity();    ///< head pose of this capture (template -> its frontal camera)
    Eigen::VectorXd templateWeights; ///< fitted template-delta weights (when fitTemplateWeights)
    double weightsRmsMm = 0, registrationRmsMm = 0, refineOffsetMm = 0;
    double seconds = 0;
    std::string report() const;
};

/// Fits one expression. `name` picks the template delta (templateDelta()); when the
/// template has none the fit starts from the neutral. Throws InvalidInputError on
/// a neutral of another vertex count than the template.
ExpressionFitResult fitExpression(const RigTemplate& templ, const NeutralFitResult& neutral, const std::string& name,
                                  const ScanTarget& scan, const ExpressionFitOptions& options = {});

}  // namespace wrinkle
