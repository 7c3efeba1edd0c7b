// Example 3: blendshape weights by non-negative least squares (paper 4.1, Eq. 2)
// and reconstruction E = N + sum_i alpha_i B_i (Eq. 3) on the repository's ICT-FaceKit
// face (data/ict_face.wfm: 9,409 vertices, 55 ARKit-named expressions).
// Usage: example_03_nnls_weights
#include <iostream>

#include "wrinkle/model/default_data.hpp"
#include "wrinkle/track/nnls.hpp"

int main() {
    const wrinkle::Rig rig = wrinkle::loadDefaultFaceModel().rig;
    Eigen::VectorXd truth = Eigen::VectorXd::Zero(rig.numShapes());
    for (const char* name : {"mouthSmile_L", "mouthSmile_R"}) truth[rig.find(name)] = 0.7;
    for (const char* name : {"browInnerUp_L", "browInnerUp_R"}) truth[rig.find(name)] = 0.4;
    truth[rig.find("jawOpen")] = 0.25;
    const Eigen::MatrixX3d observed = rig.reconstruct(truth);

    // Stack every vertex coordinate: A = [B_1 ... B_n], b = observed - N.
    const int m = 3 * rig.numVertices();
    Eigen::MatrixXd A(m, rig.numShapes());
    for (int i = 0; i < rig.numShapes(); ++i)
        A.col(i) = Eigen::Map<const Eigen::VectorXd>(rig.deltas[i].data(), m);
    const Eigen::MatrixX3d diff = observed - rig.neutral.vertices;
    const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(diff.data(), m);
    wrinkle::NnlsOptions o;
    o.upperBound = 1.0;
    const wrinkle::NnlsResult r = wrinkle::solveNnls(A, b, o);
    const double err = (r.x - truth).cwiseAbs().maxCoeff();
    std::cout << r.report() << "\nmax weight error: " << err << "\n";
    return err < 1e-6 ? 0 : 1;
}
