/// \file displace/wrinkle_displacement.hpp
/// Wrinkle geometry generation (paper 3.3, last paragraph): put a synthesized
/// height image H_s (mm) onto a face mesh. Steps:
///  1. map: every vertex gets a position in the height image, through a camera
///     (projection; occluded vertices, found with the renderer's depth buffer,
///     take no height) or through the mesh UVs (height image in texture space);
///  2. refine: faces that cover the wrinkle neighbourhood are split (masked
///     midpoint subdivision, geometry/subdivision.hpp) until their longest edge
///     spans at most `targetEdgePx` image pixels; original vertices keep their
///     indices, UVs are kept;
///  3. displace: vertices inside the neighbourhood (wrinkle pixels dilated by
///     `neighbourhoodPx`, paper: 5 px) move along their normals by the bilinearly
///     sampled height converted to mesh units; all others stay;
///  4. smooth: Laplacian smoothing (geometry/laplacian_smoothing.hpp) of the offsets,
///     restricted to the displaced vertices (heights tapered at the border), optionally
///     feathered over a few edge rings around them.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/geometry/laplacian_smoothing.hpp"

namespace wrinkle {

/// Where the height image lives.
enum class HeightSpace {
    Image,  ///< photo pixels, vertices projected by a camera
    Uv,     ///< texture space of the mesh UVs (uv_raster.hpp texel convention)
};

/// How mesh vertices map to height-image pixels.
struct ImageMapping {
    HeightSpace space = HeightSpace::Image;
    /// Image space: the capture camera. Vertices are world points after unit
    /// conversion: x_camera = worldToCamera * (metresPerUnit * v), as in render/renderer.hpp.
    Camera camera;

    static ImageMapping throughCamera(const Camera& c) { return {HeightSpace::Image, c}; }
    static ImageMapping throughUv() { return {HeightSpace::Uv, Camera{}}; }
};

/// What Laplacian smoothing acts on after displacement.
enum class SmoothTarget {
    Displacement,  ///< the offset field (new - old positions): smooths the wrinkles, never the face shape (default)
    Positions,     ///< the displaced positions themselves (paper-literal; also flattens the base shape there)
};
/// Options of displaceWrinkles() (paper 3.3, last paragraph); lengths in px of the height image unless noted.
struct DisplaceOptions {
    double mmPerUnit = 0.0;          ///< millimetres per mesh unit; 0 = from mesh.units (error when "unknown")
    int neighbourhoodPx = 5;         ///< wrinkle neighbourhood: wrinkle pixels dilated by this radius (px; paper 3.3: 5)
    double borderTaperPx = 2.0;      ///< heights fade to 0 (smoothstep) over this many px inside the neighbourhood's border (0 = hard cut)
    // refinement
    bool refine = true;              ///< split faces covering the neighbourhood
    double targetEdgePx = 1.0;       ///< ... until their longest edge spans at most this many pixels (texels in UV space)
    int maxRefineIterations = 4;     ///< at most this many 1-to-4 rounds (each round re-measures)
    int refineMarginPx = 2;          ///< faces within this many px of the neighbourhood count as covering it
    long long maxVertices = 2'000'000;  ///< refinement stops before exceeding this many vertices
    // mapping
    double occlusionToleranceMm = 2.0;  ///< a vertex is visible when no surface lies more than this in front of it
    // smoothing
    LaplacianSmoothOptions smoothing{LaplacianWeights::Uniform, 2, 0.5, true, 0.0};  ///< iterations 0 = off
    SmoothTarget smoothTarget = SmoothTarget::Displacement;
    /// Smoothing weight falls from 1 to 0 over this many edge rings outside the displaced
    /// area. 0 (default): smoothing acts on the displaced vertices only, with the
    /// undisplaced ring as a zero boundary, so nothing outside the neighbourhood moves; the
    /// transition is then made smooth by borderTaperPx and the zero boundary. > 0 blends
    /// the smoothing into the surrounding skin and moves it a little.
    int featherRings = 0;

    /// Throws InvalidInputError naming the bad field.
    void validate() const;
};
/// What displaceWrinkles() returns: the wrinkled mesh and per-vertex diagnostics (mm).
struct DisplaceResult {
    FaceMesh mesh;                    ///< wrinkled mesh: vertices [0, #V_in) are the input's in order; UVs kept, normals updated
    FaceMesh refined;                 ///< the refined mesh before displacement (same topology as `mesh`)
    Eigen::VectorXd heightMm;         ///< per output vertex: sampled height (mm) before smoothing, 0 outside / occluded
    Eigen::VectorXd displacementMm;   ///< per output vertex: final signed offset along the normal (mm)
    std::vector<bool> inNeighbourhood;///< per output vertex: visible and inside the wrinkle neighbourhood
    std::vector<Eigen::Vector2d> pixel;  ///< per output vertex: its position in the height image (NaN when unmapped)
    int inputVertices = 0, addedVertices = 0, refineIterations = 0;
    int mappedVertices = 0;           ///< vertices with a height-image position (visible / with UV)
    int occludedVertices = 0;         ///< projected inside the image but hidden (image space)
    int displacedVertices = 0;        ///< vertices inside the neighbourhood
    double maxHeightMm = 0;           ///< max |sampled height| (before smoothing)
    double maxDisplacementMm = 0;     ///< max |final offset|
    double maxOutsideMm = 0;          ///< max |final offset| of vertices outside the neighbourhood (feathered smoothing)
    double smoothMaxChangeMm = 0, smoothMeanChangeMm = 0;  ///< what smoothing moved (max, mean over weighted vertices)
    double roughnessBeforeMm = 0, roughnessAfterMm = 0;    ///< RMS umbrella Laplacian of the offset on displaced vertices
    double mmPerUnit = 1.0;
    double secondsRefine = 0, secondsMap = 0, secondsSmooth = 0, seconds = 0;

    /// One line: vertices added, displaced, max displacement, smoothing effect, time.
    std::string report() const;
};

/// Displaces `mesh` by `heightMm` (CV_32F, mm; furrows negative) inside the
/// neighbourhood of `wrinkleMask` (CV_8U, nonzero = wrinkle pixel; same size as
/// heightMm; empty = every pixel). Image space needs camera intrinsics of the
/// height image's size. Throws InvalidInputError on an invalid mesh, unknown
/// units without mmPerUnit, size mismatches (image vs camera, mask vs height),
/// a mesh without UVs in UV space, non-finite heights or bad options.
DisplaceResult displaceWrinkles(const FaceMesh& mesh, const cv::Mat& heightMm, const cv::Mat& wrinkleMask,
                                const ImageMapping& mapping, const DisplaceOptions& options = {});

/// Per-vertex positions of `mesh` in the height image (pixels; NaN = unmapped:
/// behind the camera, outside the image, occluded or without UV) as used by
/// displaceWrinkles. `occluded` (optional) counts hidden in-image vertices.
std::vector<Eigen::Vector2d> mapVertices(const FaceMesh& mesh, const ImageMapping& mapping, cv::Size imageSize,
                                         double mmPerUnit, double occlusionToleranceMm = 2.0, int* occluded = nullptr);

/// Bilinear sample of a CV_32F image at continuous pixel (x, y) (pixel centres at
/// integers); NaN outside [0, W-1] x [0, H-1].
double sampleBilinear(const cv::Mat& image, double x, double y);

}  // namespace wrinkle
