// Example 2: synthesize wrinkle heights from a photo (paper 3.3, Eq. 1).
// A rendered skin photo whose true height is known goes through the gradient
// domain texture optimization against the built-in exemplar set; the program
// prints the correlation of the synthesized height with the truth.
// Usage: example_02_synthesize [OUT_DIR]
#include <iostream>

#include "wrinkle/facelab/builtin_exemplars.hpp"
#include "wrinkle/facelab/skin_patch.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/synthesize.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    wrinkle::BuiltinExemplarOptions eo;
    eo.patch.size = 128;  // small, so the example runs in a second
    const wrinkle::ExemplarSet set = wrinkle::builtinExemplarSet(eo);

    wrinkle::SkinPatchOptions po;  // same light as the exemplars' texture, another seed
    po.size = 128;
    po.seed = 99;
    const wrinkle::SkinPatch photo = wrinkle::makeSkinPatch(po);

    wrinkle::SynthOptions so;
    so.cacheKnn = false;  // the set lives in memory only
    const wrinkle::SynthResult r = wrinkle::synthesize(wrinkle::gradientFromImage(photo.photo), cv::Mat(), set, so);

    cv::Mat a, b;
    r.height.convertTo(a, CV_64F);
    photo.heightMm.convertTo(b, CV_64F);
    cv::Scalar ma, sa, mb, sb;
    cv::meanStdDev(a, ma, sa);
    cv::meanStdDev(b, mb, sb);
    const double corr = cv::mean((a - ma[0]).mul(b - mb[0]))[0] / (sa[0] * sb[0] + 1e-12);
    wrinkle::ExrImage exr;
    exr.add("h", r.height);
    wrinkle::writeExr(out + "/02_height.exr", exr);
    std::cout << r.report() << "\ncorrelation with the true height: " << corr << "\n";
    return corr > 0.3 ? 0 : 1;  // a working engine is far above 0.3 (the naive baseline scores ~0.05-0.09)
}
