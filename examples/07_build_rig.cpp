// Example 7: a personalized blendshape rig from RGB-D captures (paper section 4).
// The face lab renders Kinect-like scan sets of a known person (a new identity of
// the repository's ICT-FaceKit face model, data/ict_face.wfm; each expression held
// while the head turns: five views) into capture folders; buildRig fuses each set,
// fits the template's neutral (mean face + identity modes) and warps every
// expression from it.
// Prints the per-vertex error of each built shape against the true face.
// Usage: example_07_build_rig [OUT_DIR]
#include <filesystem>
#include <iostream>

#include "wrinkle/blendshape/rig_builder.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/model/default_data.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    // The template: the ICT face model's mean face, its expressions and identity modes.
    const wrinkle::RigTemplate templ =
        wrinkle::loadRigTemplate(wrinkle::findDefaultData(wrinkle::kDefaultFaceModelFile));
    // The person: another identity of the same model (the template does not know it).
    const wrinkle::FaceModel model = wrinkle::loadDefaultFaceModel();
    Eigen::VectorXd identity = Eigen::VectorXd::Zero(model.numIdentityModes());
    identity[0] = 0.8;
    identity[1] = -0.6;
    identity[2] = 0.5;
    const wrinkle::Rig truth = model.person(identity);

    const std::string captures = out + "/07_captures";
    std::filesystem::remove_all(captures);  // buildRig uses every capture folder there (an earlier run's too)
    wrinkle::ScanSetOptions so;
    so.framesPerView = 2;
    wrinkle::writeScanSet(captures, truth, {"neutral", "mouthSmile_L", "jawOpen"}, so);

    const wrinkle::RigBuildResult r = wrinkle::buildRig(templ, captures);
    wrinkle::writeRigFolder(out + "/07_rig", r.rig, r.info);
    const wrinkle::RigComparison c = wrinkle::compareRigs(r.rig, truth);
    // Baseline: the template's own mean face as this person's neutral.
    const double templateMm = wrinkle::compareRigs(templ.rig, truth).shapes.front().second.meanMm;
    std::cout << r.report() << "\n" << c.report() << "\nthe template's mean face as the neutral: mean " << templateMm
              << " mm\n";
    return r.rig.numShapes() == 2 && c.worstMeanMm < 2.0 && c.shapes.front().second.meanMm < 0.5 * templateMm ? 0 : 1;
}
