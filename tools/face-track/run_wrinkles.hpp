// face-track run: the wrinkled outputs (issue 22) kept out of main.cpp: the rig's
// wrinkle maps, the wrinkled preview (D(t) = sum_i alpha_i(t) D_i rendered on the
// tracked face, larger, the input beside it) and viewer.html. Library calls only.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "wrinkle/capture/frame.hpp"
#include "wrinkle/rig.hpp"
#include "wrinkle/track/tracker.hpp"
#include "wrinkle/wrinklemap/wrinkle_blend.hpp"
#include "wrinkle/wrinklemap/wrinkle_map.hpp"

namespace wrinkle::cli {

struct RunWrinkles {
    std::vector<WrinkleMap> maps;               ///< the rig folder's wrinkle maps (empty: none)
    std::shared_ptr<WrinkleMapBlender> blender;
    std::string describe() const;               ///< "3 wrinkle maps 1024^2" or "no wrinkle maps"
};

/// The wrinkle maps of a rig folder spec (other specs have none).
RunWrinkles loadRunWrinkles(const std::string& rigSpec, const Rig& rig);

/// The input frame (cropped to the face) beside the tracked face rendered with the
/// frame's wrinkles, both scaled so the face is about `height` px tall.
cv::Mat wrinkledPreview(const Frame& f, const Rig& rig, const TrackResult& r, double metresPerUnit,
                        const RunWrinkles& w, int height = 720);

}  // namespace wrinkle::cli
