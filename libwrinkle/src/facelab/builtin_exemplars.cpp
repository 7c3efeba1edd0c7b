#include "wrinkle/facelab/builtin_exemplars.hpp"

#include "wrinkle/error.hpp"
#include "wrinkle/exemplar/exemplar_crop.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

ExemplarSet builtinExemplarSet(const BuiltinExemplarOptions& options) {
    if (options.rotationsDeg.empty()) throw InvalidInputError("builtin exemplars: empty rotation list");
    const SkinPatch patch = makeSkinPatch(options.patch);
    Exemplar base;
    base.name = "builtin_forehead";
    const cv::Mat g = gradientFromImage(patch.photo);  // G_e from the "texture", as for a scan
    cv::Mat planes[2];
    cv::split(g, planes);
    base.gx = planes[0];
    base.gy = planes[1];
    base.h = patch.heightMm.clone();
    base.mmPerPixel = patch.mmPerPixel;
    base.meta = {{"source", "facelab skin patch"}, {"seed", options.patch.seed}, {"wrinkles", options.patch.wrinkles}};
    ExemplarSet set;
    set.lambdaHint = options.lambdaHint;
    set.gradientKind = GradientKind::Luminance;
    set.meta = {{"source", "libwrinkle built-in exemplar set (procedural skin patch)"}};
    for (double deg : options.rotationsDeg) set.exemplars.push_back(deg == 0.0 ? base : rotateExemplar(base, deg));
    set.validate("builtin exemplars");
    return set;
}

}  // namespace wrinkle
