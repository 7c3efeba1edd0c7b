/// \file blendshape/rig_io.hpp
/// Rig files (paper section 4: the personalized blendshape model): an OBJ folder
/// with a JSON manifest that the library reads back with validation, and glTF 2.0
/// export with morph targets (plus an optional animation: per-frame times,
/// blendshape weights and head pose) for Blender and three.js.
///
/// Folder layout: DIR/manifest.json, DIR/neutral.obj, DIR/<name>.obj per
/// expression (full shapes, not deltas; same topology as the neutral). The
/// manifest: {"format": "libwrinkle-rig", "version": 1, "units", "vertices",
/// "triangles", "neutral": {"file", "source"}, "expressions": [{"name", "file",
/// "source"}], "landmarkVertices", "rigidVertices", "build" (free JSON), "provenance"}.
///
/// Wrinkled versions (face-track build-rig --exemplars): an expression entry may
/// hold "wrinkled": {"file" (rig topology), "refinedFile" (optional), "map"
/// (optional wrinkle map: WrinkleMapFiles::toJson, files under wrinkled/:
/// <name>.exr with channels h (mm) and mask, <name>_normal.png 16-bit), "record"}.
/// Rigs without wrinkled versions or without maps load as before.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "wrinkle/wrinklemap/wrinkle_map.hpp"
#include "wrinkle/wrinklemap/wrinkle_map_io.hpp"
#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/rig.hpp"

namespace wrinkle {

/// The wrinkled version of one rig expression (paper 4).
struct WrinkledShape {
    std::string name;                 ///< the rig expression it belongs to
    Eigen::MatrixX3d vertices;        ///< wrinkled expression at the rig's vertices (rig topology and units)
    FaceMesh refined;                 ///< wrinkled refined mesh (own topology, UVs; may be empty)
    /// The wrinkle map in the rig's UV space (may be empty). writeRigFolder writes it;
    /// readRigFolder leaves it empty and fills `mapFiles` (load with readRigWrinkleMaps).
    WrinkleMap map;
    WrinkleMapFiles mapFiles;         ///< after readRigFolder: the map's files (absolute), empty when none
    nlohmann::json record = nlohmann::json::object();  ///< how it was made (free-form, into the manifest)
};

/// What a rig folder records besides the shapes.
struct RigFolderInfo {
    std::string neutralSource;                ///< capture the neutral came from (e.g. "captures/neutral"), may be empty
    std::vector<std::string> sources;         ///< per expression (rig.names order), may be empty or shorter
    nlohmann::json build = nlohmann::json::object();  ///< free-form build record (options, per-expression errors)
    std::string tool = "libwrinkle";          ///< written into the provenance block
    std::vector<WrinkledShape> wrinkled;      ///< wrinkled versions of some expressions (names from rig.names)
    /// Expressions without a wrinkled version and why ("name" -> reason), for the manifest.
    std::vector<std::pair<std::string, std::string>> wrinkledMissing;
};

/// Writes `rig` (validated first) to `dir` (created). Every file is written
/// atomically and the manifest last, so a folder with a manifest is complete.
/// Throws InvalidInputError for an invalid rig or a name that is empty,
/// duplicated, "neutral" or has characters outside [A-Za-z0-9_.-]; IoError when
/// a file cannot be written, a wrinkled shape names no rig expression or its
/// vertex count differs from the rig's.
void writeRigFolder(const std::string& dir, const Rig& rig, const RigFolderInfo& info = {});

/// Reads DIR/manifest.json (or a facelab `rig.json` folder: "expressions" as a
/// name list, files <name>.obj) and its OBJ files, in the manifest's units.
/// Throws IoError (missing/unreadable file) or InvalidInputError naming the file
/// (an expression whose vertex or triangle count differs from the neutral's,
/// bad manifest fields, out-of-range landmark or rigid vertices). The wrinkled
/// versions are read into info->wrinkled (same checks: rig topology for "file").
Rig readRigFolder(const std::string& dir, RigFolderInfo* info = nullptr);

/// Loads the wrinkle maps listed in `info` (after readRigFolder), in the order of
/// info.wrinkled; shapes without a map are skipped. Empty when the rig has none.
/// Throws like readWrinkleMap (missing, truncated or wrong-size files).
std::vector<WrinkleMap> readRigWrinkleMaps(const RigFolderInfo& info);

/// The wrinkled rig: `smooth` with each expression that has a wrinkled shape
/// replaced by it (same neutral and topology, so it exports as morph targets);
/// the others stay smooth. Throws InvalidInputError on a name the rig lacks or a
/// vertex count mismatch.
Rig wrinkledRig(const Rig& smooth, const std::vector<WrinkledShape>& wrinkled);

/// An animation of a rig for glTF export (e.g. face-track's tracked performance).
struct RigAnimation {
    std::string name = "performance";
    std::vector<double> times;               ///< seconds, strictly increasing (need not start at 0)
    std::vector<Eigen::VectorXd> weights;    ///< per frame, rig.numShapes() blendshape weights (paper Eq. 3)
    /// Optional per frame (empty = no pose channel): head pose x_camera = pose *
    /// (metresPerUnit * x_rig), the capture/tracker convention. Exported as the head
    /// node's motion in a y-up glTF world whose camera sits at the origin looking down -z.
    std::vector<Pose> headPoses;
};
/// Options of exportGltf(): what goes into the glTF 2.0 file (morph targets, animation).
struct GltfExportOptions {
    bool binary = false;       ///< true: .glb; false: .gltf with the buffer embedded (base64). A ".glb" path forces binary.
    bool uvs = true;           ///< export TEXCOORD_0 when the neutral has UVs (vertices split at UV seams)
    bool normals = true;       ///< export NORMAL of the neutral (morph targets carry positions only)
    double metresPerUnit = 0;  ///< 0 = from rig.neutral.units ("unknown" -> 1, i.e. written unscaled)
    /// Optional wrinkle maps (wrinklemap/wrinkle_map.hpp; names = rig expressions,
    /// needs UVs), embedded as PNG textures in the buffer. glTF has no standard
    /// blend of textures, so they are described in mesh.extras.wrinkleMaps:
    ///   {"format": "libwrinkle-wrinkle-maps", "version": 1,
    ///    "blend": "D(t) = sum_i weights[target_i](t) * mask_i * h_i (mm along the normal)",
    ///    "texCoord": 0, "maps": [{"name", "target" (morph target index),
    ///    "displacementTexture", "normalTexture" (texture indices), "width", "height",
    ///    "mmPerTexel", "maxAbsMm", "decode": {"offsetMm", "scaleMm"}}]}
    /// Displacement texture: RGBA8, code = 256 R + G (16 bits), h = offsetMm + scaleMm
    /// * code, B = region mask * 255, A = 255. Normal texture: the 8-bit tangent-space
    /// normal map (R = x along u, G = y along v, B = z). Texels follow TEXCOORD_0.
    const std::vector<WrinkleMap>* wrinkleMaps = nullptr;
    int textureMaxSide = 2048;  ///< maps larger than this are downsampled (area) for the file
};
/// What exportGltf() wrote (counts and buffer size, for reports).
struct GltfExportResult {
    int vertices = 0;          ///< glTF vertices (>= rig vertices when UV seams split them)
    int targets = 0;           ///< morph targets (= rig.numShapes())
    int frames = 0;            ///< animation keyframes (0 = no animation)
    int wrinkleMaps = 0;       ///< wrinkle maps embedded as textures
    long long bytes = 0;       ///< size of the binary buffer
    std::string report() const;
};

/// Writes `rig` as a glTF 2.0 scene: one node "head" with one mesh whose morph
/// targets are the deltas B_i (names in mesh.extras.targetNames), positions in
/// metres, y up, face toward +z. With `animation`, adds an animation with a
/// "weights" channel (LINEAR) and, when headPoses are given, "translation" and
/// "rotation" channels. Throws InvalidInputError for an invalid rig or an
/// animation whose lists disagree in length, have the wrong number of weights or
/// non-increasing times; IoError when the file cannot be written (atomic).
GltfExportResult exportGltf(const std::string& path, const Rig& rig, const GltfExportOptions& options = {},
                            const RigAnimation* animation = nullptr);

/// Reads back a glTF/GLB written by exportGltf (or any file whose first mesh has
/// morph targets with POSITION deltas): neutral positions in metres (units "m"),
/// triangles, one delta per target (names from extras.targetNames, else
/// "target<i>"). Vertices split at UV seams stay split. Throws IoError naming the file.
Rig importGltfRig(const std::string& path);

}  // namespace wrinkle
