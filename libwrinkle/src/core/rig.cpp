#include "wrinkle/rig.hpp"

#include "wrinkle/error.hpp"

namespace wrinkle {

Eigen::MatrixX3d Rig::reconstruct(const Eigen::VectorXd& weights) const {
    if (weights.size() != numShapes())
        throw InvalidInputError("rig: " + std::to_string(weights.size()) + " weights for " +
                                std::to_string(numShapes()) + " blendshapes");
    Eigen::MatrixX3d E = neutral.vertices;
    for (int i = 0; i < numShapes(); ++i)
        if (weights[i] != 0.0) E.noalias() += weights[i] * deltas[i];
    return E;
}

FaceMesh Rig::expression(int i) const {
    if (i < 0 || i >= numShapes()) throw InvalidInputError("rig: no expression " + std::to_string(i));
    FaceMesh m = neutral;
    m.vertices += deltas[i];
    m.normals.resize(0, 3);
    return m;
}

int Rig::find(const std::string& name) const {
    for (int i = 0; i < static_cast<int>(names.size()); ++i)
        if (names[i] == name) return i;
    return -1;
}

void Rig::validate(const std::string& what) const {
    neutral.validate(what + " neutral");
    if (names.size() != deltas.size())
        throw InvalidInputError(what + ": " + std::to_string(names.size()) + " names for " +
                                std::to_string(deltas.size()) + " shapes");
    for (size_t i = 0; i < deltas.size(); ++i) {
        if (deltas[i].rows() != neutral.vertices.rows())
            throw InvalidInputError(what + ": expression '" + names[i] + "' has " + std::to_string(deltas[i].rows()) +
                                    " vertices, the neutral has " + std::to_string(neutral.vertices.rows()));
        if (!deltas[i].allFinite()) throw InvalidInputError(what + ": expression '" + names[i] + "' has non-finite values");
    }
    for (int v : landmarkVertices)
        if (v < 0 || v >= numVertices()) throw InvalidInputError(what + ": landmark vertex " + std::to_string(v) + " out of range");
    for (int v : rigidVertices)
        if (v < 0 || v >= numVertices()) throw InvalidInputError(what + ": rigid vertex " + std::to_string(v) + " out of range");
}

}  // namespace wrinkle
