// Example 1: load the repository's face model (the ICT-FaceKit face, data/ict_face.wfm),
// make a new person from its identity modes, pose an expression with Eq. 3
// (E = N + sum_i alpha_i B_i) and write a shaded preview PNG.
// Usage: example_01_render_face [OUT_DIR]
#include <filesystem>
#include <iostream>

#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/render/preview.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    const wrinkle::FaceModel model = wrinkle::loadDefaultFaceModel();
    Eigen::VectorXd identity = Eigen::VectorXd::Zero(model.numIdentityModes());
    identity[0] = 1.0;  // one standard deviation along the first identity mode
    identity[1] = -0.5;
    const wrinkle::Rig rig = model.person(identity);
    Eigen::VectorXd weights = Eigen::VectorXd::Zero(rig.numShapes());
    for (const char* name : {"mouthSmile_L", "mouthSmile_R"}) weights[rig.find(name)] = 0.8;
    for (const char* name : {"browInnerUp_L", "browInnerUp_R"}) weights[rig.find(name)] = 0.5;
    wrinkle::FaceMesh posed = rig.neutral;
    posed.vertices = rig.reconstruct(weights);
    const std::string path = out + "/01_render_face.png";
    wrinkle::writePreview(path, posed);
    std::cout << "rig: " << rig.numVertices() << " vertices, " << rig.numShapes() << " expressions, "
              << model.numIdentityModes() << " identity modes; wrote " << path << "\n";
    return std::filesystem::exists(path) ? 0 : 1;
}
