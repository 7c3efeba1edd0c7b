// Morphable face model: identity modes on top of a rig.
#include "wrinkle/model/face_model.hpp"

#include "wrinkle/error.hpp"

namespace wrinkle {

Eigen::MatrixX3d FaceModel::shape(const Eigen::VectorXd& identity, const Eigen::VectorXd& expression) const {
    if (identity.size() > numIdentityModes())
        throw InvalidInputError(name + ": " + std::to_string(identity.size()) + " identity coefficients for " +
                                std::to_string(numIdentityModes()) + " modes");
    if (expression.size() > rig.numShapes())
        throw InvalidInputError(name + ": " + std::to_string(expression.size()) + " expression weights for " +
                                std::to_string(rig.numShapes()) + " shapes");
    Eigen::MatrixX3d v = rig.neutral.vertices;
    for (Eigen::Index k = 0; k < identity.size(); ++k)
        if (identity[k] != 0.0) v.noalias() += identity[k] * identityModes[k];
    for (Eigen::Index i = 0; i < expression.size(); ++i)
        if (expression[i] != 0.0) v.noalias() += expression[i] * rig.deltas[i];
    return v;
}

Rig FaceModel::person(const Eigen::VectorXd& identity) const {
    Rig r = rig;
    r.neutral.vertices = shape(identity, Eigen::VectorXd());
    updateNormals(r.neutral);
    return r;
}

void FaceModel::validate(const std::string& what) const {
    rig.validate(what);
    if (identityNames.size() != identityModes.size())
        throw InvalidInputError(what + ": " + std::to_string(identityNames.size()) + " identity names for " +
                                std::to_string(identityModes.size()) + " modes");
    if (!detectorLandmarkVertices.empty() && detectorLandmarkVertices.size() != 68)
        throw InvalidInputError(what + ": " + std::to_string(detectorLandmarkVertices.size()) +
                                " detector landmark vertices, need 68 or none");
    for (int v : detectorLandmarkVertices)
        if (v < 0 || v >= rig.numVertices()) throw InvalidInputError(what + ": detector landmark vertex out of range");
    for (size_t k = 0; k < identityModes.size(); ++k) {
        if (identityModes[k].rows() != rig.numVertices())
            throw InvalidInputError(what + ": identity mode " + std::to_string(k) + " has " +
                                    std::to_string(identityModes[k].rows()) + " vertices, the neutral has " +
                                    std::to_string(rig.numVertices()));
        if (!identityModes[k].allFinite())
            throw InvalidInputError(what + ": identity mode " + std::to_string(k) + " has non-finite values");
    }
}

}  // namespace wrinkle
