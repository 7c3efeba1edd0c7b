/// \file facelab/builtin_exemplars.hpp
/// A built-in exemplar set, so the demo and tests run without a real scan: a
/// procedural wrinkled skin patch (facelab/skin_patch.hpp) plays the paper's
/// forehead crop of M_e + T_e (section 3.1). G_e is the Sobel gradient of the
/// patch's shaded photo (as from a scan texture), H_e its height in mm, and the
/// crop is rotated by 0, 30, ..., 150 degrees with the gradient vectors turned.
#pragma once

#include <vector>

#include "wrinkle/facelab/skin_patch.hpp"
#include "wrinkle/synth/exemplar_set.hpp"

namespace wrinkle {
/// Options of builtinExemplarSet(): the patch that plays the scan crop, and the rotations.
struct BuiltinExemplarOptions {
    SkinPatchOptions patch = [] {
        SkinPatchOptions p;
        p.size = 256;          // the paper-sized 256^2 exemplar at 0.25 mm/px (64 mm of skin)
        p.wrinkles = 7;
        p.seed = 20140816;
        return p;
    }();
    std::vector<double> rotationsDeg{0, 30, 60, 90, 120, 150};  ///< paper: six rotated exemplars
    double lambdaHint = 10.0;                                   ///< paper's lambda of Eq. 1
};

/// Builds the set (one exemplar per rotation; rotated ones have masked borders).
/// Throws InvalidInputError on bad patch options or an empty rotation list.
ExemplarSet builtinExemplarSet(const BuiltinExemplarOptions& options = {});

}  // namespace wrinkle
