// Example 3: blendshape weights by non-negative least squares (paper 4.1, Eq. 2)
// and reconstruction E = N + sum_i alpha_i B_i (Eq. 3) on the built-in face.
// Usage: example_03_nnls_weights
#include <iostream>

#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/track/nnls.hpp"

int main() {
    wrinkle::FaceLabOptions fo;
    fo.columns = 61;
    fo.rows = 51;
    const wrinkle::Rig rig = wrinkle::builtinFace(fo);
    Eigen::VectorXd truth = Eigen::VectorXd::Zero(rig.numShapes());
    truth[rig.find("smile")] = 0.7;
    truth[rig.find("browRaiser")] = 0.4;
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
