// Links the installed libwrinkle: reconstructs a one-triangle rig and writes,
// then reads back, an OBJ. Prints "consumer ok" on success.
#include <wrinkle/config.hpp>
#include <wrinkle/io/mesh_io.hpp>
#include <wrinkle/rig.hpp>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : "consumer_triangle.obj";
    wrinkle::Rig rig;
    rig.neutral.vertices.resize(3, 3);
    rig.neutral.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0;
    rig.neutral.triangles.resize(1, 3);
    rig.neutral.triangles << 0, 1, 2;
    rig.names = {"lift"};
    rig.deltas = {Eigen::MatrixX3d::Zero(3, 3)};
    rig.deltas[0](2, 2) = 1.0;
    Eigen::VectorXd w(1);
    w << 0.5;
    rig.neutral.vertices = rig.reconstruct(w);
    wrinkle::writeMesh(out, rig.neutral);
    const wrinkle::FaceMesh back = wrinkle::readMesh(out);
    if (back.numVertices() != 3 || back.vertices(2, 2) != 0.5) return 1;
    std::printf("consumer ok (libwrinkle %s)\n", WRINKLE_VERSION_STRING);
    return 0;
}
