// Example 1: build the built-in face rig, pose an expression with Eq. 3
// (E = N + sum_i alpha_i B_i) and write a shaded preview PNG.
// Usage: example_01_render_face [OUT_DIR]
#include <filesystem>
#include <iostream>

#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/render/preview.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    const wrinkle::Rig rig = wrinkle::builtinFace();
    Eigen::VectorXd weights = Eigen::VectorXd::Zero(rig.numShapes());
    weights[rig.find("smile")] = 0.8;
    weights[rig.find("browRaiser")] = 0.5;
    wrinkle::FaceMesh posed = rig.neutral;
    posed.vertices = rig.reconstruct(weights);
    const std::string path = out + "/01_render_face.png";
    wrinkle::writePreview(path, posed);
    std::cout << "rig: " << rig.numVertices() << " vertices, " << rig.numShapes() << " expressions; wrote " << path
              << "\n";
    return std::filesystem::exists(path) ? 0 : 1;
}
