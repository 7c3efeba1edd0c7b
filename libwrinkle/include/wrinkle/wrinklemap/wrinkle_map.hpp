/// \file wrinklemap/wrinkle_map.hpp
/// Module wrinklemap: wrinkled animation on maps. Per-expression wrinkle maps in the rig's UV space (paper section 4, Eq. 3 with
/// wrinkled blendshapes): the wrinkle displacement D_i of expression i along the
/// surface normal, in millimetres, baked from the offline stage's wrinkled mesh
/// (pipeline/wrinkle_synth_pipeline.hpp) into the texel grid of the mesh UVs.
///
/// Why maps: a rig's vertices are 2-5 mm apart on the face (ICT-FaceKit), furrows
/// are 0.5-2 mm wide, so vertices cannot carry them; a map at <= 0.25 mm per texel
/// can, and maps blend like the shapes (wrinklemap/wrinkle_blend.hpp:
/// D(t) = sum_i alpha_i(t) D_i), in a shader or on the CPU.
///
/// Texel convention: geometry/uv_raster.hpp (column 0 = u 0, row 0 = v 1), the
/// same as RenderOptions::heightMap, so a map (or a blend of maps) renders with
/// render() directly.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include <vector>

#include "wrinkle/displace/wrinkle_displacement.hpp"
#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

/// One expression's wrinkle map.
struct WrinkleMap {
    std::string name;          ///< the rig expression it belongs to
    cv::Mat displacementMm;    ///< CV_32F H x W: offset along the normal, mm (furrows negative), 0 = none
    /// CV_8U H x W region mask: 255 inside the wrinkle regions this map came from
    /// (the detected regions' boxes, grown by the wrinkle neighbourhood), 0 outside,
    /// in between along their border. Used to confine the map when blending.
    cv::Mat mask;
    double mmPerTexel = 0;     ///< texel pitch on the face (area-weighted median over the mesh)

    int width() const { return displacementMm.cols; }
    int height() const { return displacementMm.rows; }
    bool empty() const { return displacementMm.empty(); }
    /// Largest |displacement|, mm.
    double maxAbsMm() const;
    /// Throws InvalidInputError (prefixed by `what`) when the planes are missing,
    /// of the wrong type, of different sizes, or the displacement is not finite.
    void validate(const std::string& what = "wrinkle map") const;
};

/// Texel pitch of a mesh's UV layout at a given map size.
struct MapPitch {
    double medianMm = 0;       ///< area-weighted median of sqrt(3D area / texel area) over the triangles
    double p90Mm = 0;          ///< 90th percentile (the coarsest tenth of the face)
};
/// Measures the pitch of `mesh` (units known) at `side` x `side` texels. Throws
/// InvalidInputError for a mesh without UVs or unknown units.
MapPitch measureMapPitch(const FaceMesh& mesh, int side);

/// Options of the map size choice and the bake.
struct WrinkleMapOptions {
    double maxPitchMm = 0.25;  ///< the map side is chosen so that the median pitch is at most this
    int minSide = 256;         ///< ... but at least this
    int maxSide = 4096;        ///< ... and at most this (the pitch is then coarser; see MapPitch)
    int maskGrowPx = 0;        ///< grow the region boxes by this many photo px beyond the neighbourhood (0 = none)
};
/// The square map side (a multiple of 64, the blender's tile) for `mesh`.
int wrinkleMapSide(const FaceMesh& mesh, const WrinkleMapOptions& options = {});

/// Bakes the wrinkle displacement of one wrinkle-stage result into a `side` x
/// `side` map over the UVs of its wrinkled mesh (displaced.mesh, the refined mesh,
/// whose final per-vertex offsets displacementMm are interpolated over its UV
/// triangles) and the region mask: `regionBoxes` (height-image pixels, e.g. the
/// detected regions of WrinkleSynthResult::detect), grown by 6 + maskGrowPx px,
/// through each vertex's height-image position (displaced.pixel). Texels outside
/// every triangle are 0. Throws InvalidInputError when the mesh has no UVs or the
/// result has no per-vertex displacement.
WrinkleMap bakeWrinkleMap(const DisplaceResult& displaced, const std::vector<cv::Rect>& regionBoxes, int side,
                          const WrinkleMapOptions& options = {});

/// Tangent-space normal map of a displacement map on `mesh` (the rig neutral: its
/// UV layout and 3D positions give the texel pitch along u and v): per texel
/// n = normalize(-dD/dx_u, -dD/dy_v, 1) with the derivatives in mm per mm of skin,
/// +x along u, +y along v (glTF/OpenGL convention), +z out of the skin. Returns
/// CV_16UC3 in OpenCV's BGR order (so a PNG holds R = x, G = y, B = z), each
/// component encoded as (n + 1) / 2 * 65535; texels off the mesh are (0, 0, 1).
cv::Mat tangentNormalMap(const cv::Mat& displacementMm, const FaceMesh& mesh);

}  // namespace wrinkle
