/// \file pipeline/wrinkle_synth_pipeline.hpp
/// The offline wrinkle stage for one photo (paper section 3, Fig. 2): salient
/// wrinkle regions (3.2) -> gradient-domain synthesis of a height image (3.3,
/// Eq. 1) -> wrinkle geometry on the face mesh (3.3, last paragraph). This is
/// what `wrinkle-synth run` calls; every stage keeps its own Options.
///
/// Light (beyond the paper, FINDINGS.md): the exemplars' gradients must be shaded
/// like the photo. With a camera, the photo's light is estimated once from the
/// rendered mesh normals (camera frame), then expressed in each region's local
/// surface frame, and the exemplars are relit from their own heights per region.
/// Each region is also synthesized on its tangent plane (flattenRegions): the photo
/// of a curved face is foreshortened where the skin turns away from the camera
/// (crow's feet: about 2x across), the exemplars are not.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/detect/wrinkle_regions.hpp"
#include "wrinkle/displace/wrinkle_displacement.hpp"
#include "wrinkle/model/face_fit.hpp"
#include "wrinkle/pipeline/height_from_shading.hpp"
#include "wrinkle/progress.hpp"
#include "wrinkle/synth/exemplar_set.hpp"
#include "wrinkle/synth/light.hpp"
#include "wrinkle/synth/specular.hpp"
#include "wrinkle/synth/synthesize.hpp"
#include "wrinkle/wrinklemap/wrinkle_map.hpp"

namespace wrinkle {

/// How the exemplars' gradient channels are matched to the photo's light.
enum class LightMode {
    Exemplar,   ///< use the exemplars' stored gradients as they are (texture light, paper)
    Global,     ///< one light for the whole photo: from mesh normals (camera) or the gradients (UV)
    PerRegion,  ///< camera only: the global light turned into each region's surface frame (default)
};
/// "exemplar", "global", "per-region"; parseLightMode throws InvalidInputError on other text.
std::string toString(LightMode mode);
LightMode parseLightMode(const std::string& text);

/// One job's inputs.
struct WrinkleSynthInput {
    cv::Mat image;                   ///< CV_8UC3 BGR photo (camera) or texture-space photo (UV)
    FaceMesh mesh;                   ///< the wrinkle-free face mesh (units known or set in displace.mmPerUnit)
    ImageMapping mapping;            ///< camera (photo pixels) or UV (texture space)
    ExemplarSet exemplars;           ///< H_e, G_e pairs (paper 3.1)
    FaceLandmarks landmarks;         ///< optional 68 landmarks in the image; else from landmarkVertices; else dlib
    std::vector<int> landmarkVertices;  ///< optional 68 iBUG mesh vertices (projected or read through the UVs)
    std::string name;                ///< for messages (e.g. the photo's file name)
    /// Optional CV_8U wrinkle pixels (nonzero; e.g. painted by hand) of the image's size:
    /// replace the detected lines. Regions still come from detection, plus one region
    /// around the mask's pixels outside them.
    cv::Mat wrinkleMask;
    /// Set by fitFaceToPhoto(): the morphable-model fit that made `mesh` and the camera
    /// (report.json gets its figures; saveWrinkleSynthOutputs writes fitted.obj).
    std::shared_ptr<const FaceFit> faceFit;
};

/// A plain photo without a mesh of its own: the photo's 68 landmarks (input.landmarks
/// when found, else dlib with `landmarkOptions`, e.g. which face) fitted by fitFaceModel() (with the
/// photo itself as options.image for the outline and shading terms unless both weights are 0), and the input
/// completed with the fitted person's mesh (model units), the fitted camera, the
/// landmarks and the model's landmark vertices. Throws InvalidInputError when no face
/// is found, IoError when the dlib model is needed and missing.
void fitFaceToPhoto(WrinkleSynthInput& input, const FaceModel& model, const FaceFitOptions& options = {},
                    const DlibLandmarkOptions& landmarkOptions = {});

struct WrinkleSynthOptions {
    DetectOptions detect;            ///< regions (paper 3.2); detect.neighbourhood is set from displace.neighbourhoodPx
    SynthOptions synth;              ///< synthesis (paper 3.3, Eq. 1); inputMmPerPixel 0 = measured from the mesh
    DisplaceOptions displace;        ///< geometry (paper 3.3 end)
    LightMode light = LightMode::PerRegion;
    /// Camera: the photo's light in the camera frame is known (e.g. a lab capture):
    /// `cameraLight` is used instead of the estimate from the rendered mesh normals.
    bool knownLight = false;
    Light cameraLight;
    /// k-NN enrichment (SynthOptions::enrichmentK) for relit exemplar sets, which cannot
    /// use the set folder's cached tables (about 1.5 s per 192^2 exemplar to build); 0 = off.
    int relitEnrichmentK = 0;
    double lightBinDeg = 10.0;       ///< regions whose local lights are within about this angle share one light
    /// Camera with a light from the photo or given: the photo's light is found before detection, and
    /// lines whose trough the face mesh's own shading under it explains (the side of the nose, the alar
    /// groove: the face's shape, not wrinkles) are dropped by the detector (DetectOptions::shading,
    /// maxShadingShare; detect/shading_edges.hpp).
    bool dropShadingEdges = true;
    /// Camera: the photo the detector sees is smoothed along its local line direction over the mesh's
    /// footprint (synth/line_directions.hpp), sigma in mm of skin (the pitch from the mesh's median depth;
    /// 0 = off, the photo as it is): a furrow that pores, JPEG noise or stubble broke into short troughs
    /// is traced as one line.
    double detectAlongMm = 0.0;
    /// The detector's DetectOptions::minLineCoherence in this pipeline (0 = off): lines where the photo runs
    /// no one way (beard stubble, pores chained into a clump) are not wrinkles.
    double minLineCoherence = 0.3;
    /// Camera, per-region light: resample each region's photo onto its tangent plane (an
    /// isotropic mm grid, affine from the rendered mesh) before synthesis and the height
    /// back after it, so exemplars are matched without the curved face's foreshortening.
    bool flattenRegions = true;
    /// Per-region light: regions larger than about this many px are split into tiles,
    /// each with its own surface frame, light and tangent plane (0 = whole regions);
    /// a tile is synthesized with `tileMarginPx` of its neighbours' pixels as context.
    int tilePx = 48;
    int tileMarginPx = 8;
    /// Camera: pixels off the rendered mesh or within this many px of its outline (the
    /// face's silhouette and the mesh border) are never wrinkle pixels (0 = off).
    int outlineMarginPx = 6;
    /// Gaussian smoothing of the photo before its gradients are taken, sigma in mm of
    /// skin (divided by the measured pitch; 0 = off). Beyond the paper: a real photo's
    /// pores, hair and JPEG noise have gradients as strong as a forehead line's, so the
    /// exemplar matching follows them and the height comes out as texture; band-limiting
    /// the photo to the scale of a furrow (a few mm wide) lets the lines lead.
    double photoSmoothMm = 0.0;
    /// ... then smoothed along its local line direction (synth/line_directions.hpp), sigma in mm
    /// of skin (0 = off; [0, 20]): sensor noise, stubble and albedo spots out, the furrows'
    /// profiles across their lines kept (the shading fit reads the same band-limited photo).
    /// depth_scale_bench 4 --photo-look with ShadingFitOptions::alongWeight 30: photo-look
    /// correlation 0.648 at 0 (photoSmoothMm 0.4), 0.664 at 1.5 (with photoSmoothMm 0.4), 0.651 at
    /// 1.5 alone; Lambertian 0.785 in each; wrinkle_synth_bench 1 --default-only mesh correlation
    /// 0.841 at 0, 0.854 at 1.5, 0.861 with alongWeight 30 too (photoSmoothMm 0.4 costs it: 0.805)
    double photoAlongMm = 1.5;
    std::string landmarkModel;       ///< dlib model for photos without landmarks ("" = default path)
    /// Camera mapping: scale the synthesized height of each detected region so that the
    /// shading it predicts on the mesh under the photo's light has the photo's contrast
    /// (pipeline/height_from_shading.hpp): the depth follows the photo, not only the exemplars.
    bool heightFromShading = true;
    /// Camera mapping: the photo's specular highlights are taken out over the face (synth/specular.hpp)
    /// before the light estimate, the synthesis and the height-from-shading steps, which all assume
    /// Lambertian skin (depth_scale_bench --photo-look).
    bool removeSpecular = true;
    SpecularOptions specular;
    /// With removeSpecular and heightFromShading: the depth-scale stage (the scale step and the shading
    /// fit) reads its own removal, `specular` with SpecularOptions::localSkinPx set to this (px; 0 = one
    /// skin colour for the face); the light estimate and the synthesis read the one with `specular`.
    /// The local skin colour helps the depth but not the exemplar match: depth_scale_bench 4 --photo-look
    /// (DS_ONLY_SCALE=1) photo-look correlation 0.673 -> 0.705 at 15 (0.698 with the local colour for every
    /// stage), Lambertian 0.788 both; wrinkle_synth_bench 5 --default-only mesh correlation 0.861 at 15 and 0
    /// (0.846 with the local colour in the synthesis, 0.861 in the light estimate alone). It costs a second
    /// removal: the light stage on the Biden portrait 0.28 -> 0.46 s.
    double depthSkinColourPx = 15.0;
    ShadingScaleOptions shadingScale;
    /// With heightFromShading, after the scale: the coarse height refitted per region to the
    /// photo's linearized shading, the synthesized height's fine band kept
    /// (pipeline/height_from_shading.hpp, fitHeightToShading()).
    bool shadingFit = true;
    ShadingFitOptions shadingFitOptions;
};

/// Per region (or tile of a region): the light used and the synthesis report.
struct RegionSynthesis {
    cv::Rect box;                    ///< written rectangle (region grown by the neighbourhood, or one tile of it), px
    Light light;                     ///< light the exemplars were relit with (region frame)
    bool relit = false;
    bool flattened = false;          ///< synthesized on the region's tangent plane (flattenRegions)
    double foreshortening = 1.0;     ///< flattened: largest / smallest mm per px of the region's photo (1 = frontal)
    double seconds = 0;
    std::string report;              ///< SynthResult::report()
};

/// Per detected region: the height scale from the photo's shading (heightFromShading).
struct RegionHeightScale {
    cv::Rect box;                    ///< the region grown by the neighbourhood, px
    ShadingScale scale;
};

struct WrinkleSynthResult {
    DetectResult detect;             ///< regions, wrinkle mask, landmarks
    cv::Mat heightMm;                ///< CV_32F image-size H_s, mm, 0 outside the wrinkle neighbourhood
    cv::Mat lineMask;                ///< CV_8U kept wrinkle line pixels (+ filled user boxes)
    LightEstimate light;             ///< the photo's light (camera frame or image frame); method "" when not estimated
    std::vector<RegionSynthesis> regions;
    DisplaceResult displace;
    double mmPerPixel = 0;           ///< skin pitch of the photo used for synthesis
    int relitSets = 0;               ///< distinct relit lights (one per light bin; each re-forms the relit gradients)
    std::vector<RegionHeightScale> heightScales;  ///< heightFromShading: one per detected region
    std::string highlights;          ///< removeSpecular: DiffuseImage::report() (empty when off or not a camera mapping)
    double secondsLandmarks = 0, secondsDetect = 0, secondsLight = 0, secondsSynth = 0, secondsDepthScale = 0,
           secondsDisplace = 0, seconds = 0;
    /// Several lines: one per stage, then "total ... s".
    std::string report() const;
};

/// Runs detect -> synthesize -> displace. Throws InvalidInputError on an empty
/// image, an image whose size differs from the camera's, a mesh without UVs in UV
/// mode, an empty exemplar set or bad options; IoError when the dlib model is needed
/// and missing. A photo without wrinkle regions gives the unchanged (refined-free) mesh.
WrinkleSynthResult runWrinkleSynth(const WrinkleSynthInput& input, const WrinkleSynthOptions& options = {},
                                   const ProgressCallback& progress = {});

/// An approximate camera for a photo of a face and a mesh of (about) that face:
/// perspective-n-point (OpenCV solvePnP) of the mesh's 68 landmark vertices onto
/// the photo's 68 landmarks, with the focal length `focalPx` (0 = 1.2 x the longer
/// image side, a portrait lens). Starts from a frontal pose (mesh y up, face
/// toward +z). `metresPerUnit` as in render(). Throws InvalidInputError when the
/// landmarks are not 68 or not found. `rmsPx` (optional) gets the reprojection RMS.
Camera fitCameraToLandmarks(const FaceMesh& mesh, const std::vector<int>& landmarkVertices,
                            const FaceLandmarks& landmarks, cv::Size imageSize, double metresPerUnit,
                            double focalPx = 0.0, double* rmsPx = nullptr);

/// Which files saveWrinkleSynthOutputs writes.
struct WrinkleSynthOutputOptions {
    std::string meshFormat = "obj";  ///< "obj" (keeps UVs) or "ply"
    /// preview.png: mesh before / after, same light; with a camera also the photo beside the
    /// camera view, the whole face at face scale and a close-up of the strongest region (each:
    /// photo, height colour map, before and after under a raking light at the preview's width)
    bool preview = false;
    /// wrinkle_map.exr (h mm, mask) + wrinkle_map_normal.png (16-bit tangent-space normals):
    /// the wrinkles in the mesh's UV space (wrinklemap/wrinkle_map.hpp), when the mesh
    /// has UVs and known units.
    bool wrinkleMap = true;
    WrinkleMapOptions mapOptions;    ///< its size (<= 0.25 mm per texel up to maxSide)
};

/// Writes into `folder` (created): wrinkled.{obj|ply}, height.exr (channels h, mask),
/// wrinkle_map.exr + wrinkle_map_normal.png (options.wrinkleMap),
/// regions.json, overlay.png, report.json and, when asked, preview.png. All files are
/// first written to a staging folder inside `folder` and moved into place only when
/// every one succeeded, so a failure leaves no partial outputs. report.json moves in
/// last and is the folder's completion marker (wrinkleSynthOutputsComplete). Staging
/// folders left by a killed process are removed. Returns the file names.
std::vector<std::string> saveWrinkleSynthOutputs(const WrinkleSynthResult& result, const WrinkleSynthInput& input,
                                                 const std::string& folder, const WrinkleSynthOutputOptions& options = {});

/// True when `folder` holds a finished saveWrinkleSynthOutputs result: report.json
/// exists, parses, and (when `inputName` is given) names that input. Batch reruns
/// skip such jobs. Never throws.
bool wrinkleSynthOutputsComplete(const std::string& folder, const std::string& inputName = "");

}  // namespace wrinkle
