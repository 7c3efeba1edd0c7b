/// \file blendshape/rig_wrinkles.hpp
/// Wrinkled blendshapes (paper section 4: "for each expression, we use its
/// frontal RGB image to synthesize wrinkles"): for every expression of a built
/// rig, the offline wrinkle stage (pipeline/wrinkle_synth_pipeline.hpp: detect ->
/// synthesize -> displace) runs on that expression's frontal frame with the
/// registered expression mesh and the capture camera (the fit's head pose), so
/// the rig keeps both the smooth and the wrinkled version of each expression.
///
/// Each wrinkled expression comes in two forms (rig_io.hpp WrinkledShape):
///  - refined: the pipeline's output as it is, faces under the wrinkles split
///    until an edge spans about one photo pixel, so the furrows are resolved;
///    its topology is its own (another vertex count per expression);
///  - rig topology: the same wrinkled surface at the rig's own vertices (the
///    refined mesh's first #V vertices, which the refinement keeps in order and
///    displaces like the others), so it is a morph target of the rig's neutral
///    and a drop-in wrinkled rig (wrinkledRig()) for glTF and the tracker. It holds
///    only the wrinkle detail the rig's vertex spacing can carry;
///  - wrinkle map (wrinklemap/wrinkle_map.hpp): the refined mesh's displacement
///    baked into the rig's UV space at <= 0.25 mm per texel (when the map size
///    limit allows), with its region mask; maps of all expressions share one size,
///    so a frame's wrinkles are their blend by the tracked weights (wrinkle_blend.hpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "wrinkle/blendshape/rig_builder.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/wrinklemap/wrinkle_map.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/progress.hpp"

namespace wrinkle {

/// Options of synthesizeRigWrinkles(): the wrinkle stage run on every expression.
struct RigWrinkleOptions {
    WrinkleSynthOptions synth;          ///< per expression (paper 3 defaults)
    bool keepRefined = true;            ///< keep the refined wrinkled meshes (else only the rig-topology shapes)
    std::vector<std::string> expressions;  ///< rig expressions to wrinkle (empty = all)
    bool maps = true;                   ///< bake a wrinkle map per expression (WrinkledShape::map)
    WrinkleMapOptions mapOptions;       ///< its size (one side for every expression, from the rig's UVs)
};

/// What happened to one expression.
struct RigWrinkleReport {
    std::string name;
    bool ok = false;                    ///< a wrinkled version was made (possibly without any wrinkle found)
    std::string failure;                ///< why the smooth version is kept alone (empty when ok)
    int regions = 0;                    ///< wrinkle regions detected in the frontal frame
    int displacedVertices = 0;          ///< of the refined mesh
    int displacedRigVertices = 0;       ///< of the rig's own vertices
    int refinedVertices = 0;            ///< vertex count of the refined mesh
    double maxDisplacementMm = 0;       ///< refined mesh
    double maxRigDisplacementMm = 0;    ///< rig-topology shape vs the smooth expression
    double maxOutsideMm = 0;            ///< largest offset outside the wrinkle neighbourhood (refined mesh)
    double seconds = 0;                 ///< this expression's wrinkle stage
    int mapSide = 0;                    ///< wrinkle map texels per side (0 = no map)
    double mapMmPerTexel = 0;           ///< its pitch on the face (median)
    double mapMaxAbsMm = 0;             ///< largest |D| of the map
    std::string synthReport;            ///< WrinkleSynthResult::report()
    std::string line() const;           ///< one line for progress output
    nlohmann::json toJson() const;
};

/// What synthesizeRigWrinkles() returns.
struct RigWrinkleResult {
    std::vector<WrinkledShape> shapes;  ///< one per successful expression (rig.names order)
    std::vector<RigWrinkleReport> expressions;  ///< one per expression tried
    /// Per successful expression (shapes order): the rig-topology shape's per-vertex
    /// flag "inside the wrinkle neighbourhood" (visible and displaced), for scoring.
    std::vector<std::vector<bool>> rigNeighbourhood;
    /// Template shapes (FrontalView::captured false: no capture saw them) left smooth and not
    /// tried, when RigWrinkleOptions::expressions does not name them.
    std::vector<std::string> notCaptured;
    double seconds = 0;
    int failed() const;
    std::string report() const;         ///< one line
    /// Copies the shapes and the failures into `info` (writeRigFolder's wrinkled entries).
    void addTo(RigFolderInfo& info) const;
};

/// Runs the wrinkle stage on every expression i of `rig` with views[i] (the
/// frontal frame and camera of its capture) and `exemplars` (paper 3.1). An
/// expression whose stage fails (no colour frame, a camera that does not fit the
/// image, any library error) is reported and keeps its smooth shape only; the
/// others go on. Template shapes (FrontalView::captured false) have no frame: they are
/// skipped (RigWrinkleResult::notCaptured) unless options.expressions names them, then they
/// fail with that reason. Progress: one stage per expression ("wrinkles <name>").
/// Throws InvalidInputError when views and rig shapes differ in number or the
/// exemplar set is empty.
RigWrinkleResult synthesizeRigWrinkles(const Rig& rig, const std::vector<FrontalView>& views,
                                       const ExemplarSet& exemplars, const RigWrinkleOptions& options = {},
                                       const ProgressCallback& progress = {});

/// Same for a buildRig() result (its rig and views).
RigWrinkleResult synthesizeRigWrinkles(const RigBuildResult& built, const ExemplarSet& exemplars,
                                       const RigWrinkleOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace wrinkle
