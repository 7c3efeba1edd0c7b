/// \file blendshape/viewer_html.hpp
/// The animation viewer: one self-contained HTML page that plays a glTF file
/// written by exportGltf (rig_io.hpp: morph targets, the weight and head-pose
/// animation and, when present, the wrinkle maps as textures) with three.js.
/// Per frame the page morphs the mesh by the frame's weights (Eq. 3 on the
/// vertices) and blends the wrinkle maps in the fragment shader (Eq. 3 on the
/// maps: the maps' tangent-space slopes weighted by the frame's weights and the
/// region masks). Controls: play/pause, a frame slider, wrinkles on/off, head
/// motion on/off. three.js (npm "three", copied into the build tree at configure
/// time, cmake/WrinkleWebPackages.cmake), the glTF and its images are all inside
/// the page: nothing is fetched when it is opened (file:// works).
/// URL options (for tests and screenshots): ?frame=K, wrinkles=0|1, pose=0|1,
/// show=mask:NAME (the map's region mask in white), bench=N (render N frames and
/// put the frame rate into the page title), size=WxH.
#pragma once

#include <string>

namespace wrinkle {

/// Options of writeViewerHtml().
struct ViewerOptions {
    std::string threeJs;            ///< path of three.min.js; "" = findThreeJs()
    std::string title = "libwrinkle animation";
};

/// three.min.js for the viewer: $WRINKLE_THREEJS when set, else the build tree's
/// npm copy, else the installed copy (share/libwrinkle); "" when none exists.
std::string findThreeJs();

/// Writes `path` (atomically) from the glTF file `gltfPath` (.gltf with its buffer
/// embedded, as exportGltf writes it). Throws IoError when three.js or the glTF
/// cannot be read (naming the file) or the page cannot be written,
/// InvalidInputError when the glTF is not JSON with an embedded buffer.
void writeViewerHtml(const std::string& path, const std::string& gltfPath, const ViewerOptions& options = {});

}  // namespace wrinkle
