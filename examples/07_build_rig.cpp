// Example 7: a personalized blendshape rig from RGB-D captures (paper section 4).
// The face lab renders Kinect-like scan sets of a known face (each expression
// held while the head turns: five views) into capture folders; buildRig fuses
// each set, fits the template's neutral and warps every expression from it.
// Prints the per-vertex error of each built shape against the true face.
// Usage: example_07_build_rig [OUT_DIR]
#include <iostream>

#include "wrinkle/blendshape/rig_builder.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/io/atomic_file.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    wrinkle::FaceLabOptions fo;  // a coarse grid keeps the example fast
    fo.columns = 81;
    fo.rows = 67;
    wrinkle::RigTemplate templ;
    templ.name = "builtin (coarse)";
    templ.rig = wrinkle::builtinFace(fo);
    const wrinkle::Rig& truth = templ.rig;  // the person is the template's own face here

    const std::string captures = out + "/07_captures";
    wrinkle::ScanSetOptions so;
    so.framesPerView = 2;
    wrinkle::writeScanSet(captures, truth, {"neutral", "smile", "mouthOpen"}, so);

    const wrinkle::RigBuildResult r = wrinkle::buildRig(templ, captures);
    wrinkle::writeRigFolder(out + "/07_rig", r.rig, r.info);
    const wrinkle::RigComparison c = wrinkle::compareRigs(r.rig, truth);
    std::cout << r.report() << "\n" << c.report() << "\n";
    return r.rig.numShapes() == 2 && c.worstMeanMm < 2.0 ? 0 : 1;
}
