#include "wrinkle/face_mesh.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "wrinkle/error.hpp"

namespace wrinkle {

void FaceMesh::validate(const std::string& what) const {
    if (vertices.rows() == 0) throw InvalidInputError(what + ": mesh has no vertices");
    if (triangles.rows() == 0) throw InvalidInputError(what + ": mesh has no faces");
    if (!vertices.allFinite()) {
        for (Eigen::Index i = 0; i < vertices.rows(); ++i)
            if (!vertices.row(i).allFinite())
                throw InvalidInputError(what + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
    const int nv = numVertices();
    for (Eigen::Index f = 0; f < triangles.rows(); ++f)
        for (int c = 0; c < 3; ++c)
            if (triangles(f, c) < 0 || triangles(f, c) >= nv)
                throw InvalidInputError(what + ": face " + std::to_string(f) + " refers to vertex " +
                                        std::to_string(triangles(f, c)) + " (mesh has " + std::to_string(nv) + ")");
    if (uvTriangles.rows() > 0) {
        if (uvTriangles.rows() != triangles.rows())
            throw InvalidInputError(what + ": UV faces (" + std::to_string(uvTriangles.rows()) +
                                    ") do not match faces (" + std::to_string(triangles.rows()) + ")");
        const auto nt = uvs.rows();
        if (uvTriangles.minCoeff() < 0 || uvTriangles.maxCoeff() >= nt)
            throw InvalidInputError(what + ": a face refers to a texture coordinate out of range");
        if (!uvs.allFinite()) throw InvalidInputError(what + ": a texture coordinate is not finite");
    }
    if (normals.rows() > 0 && normals.rows() != vertices.rows())
        throw InvalidInputError(what + ": normal count does not match vertex count");
}

Eigen::MatrixX3d computeVertexNormals(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F) {
    Eigen::MatrixX3d N = Eigen::MatrixX3d::Zero(V.rows(), 3);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
        const Eigen::Vector3d n = (b - a).cross(c - a);  // length = 2 * area: area weighting
        for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n.transpose();
    }
    for (Eigen::Index i = 0; i < N.rows(); ++i) {
        const double len = N.row(i).norm();
        if (len > 0 && std::isfinite(len))
            N.row(i) /= len;
        else
            N.row(i) = Eigen::RowVector3d(0, 0, 1);
    }
    return N;
}

void updateNormals(FaceMesh& mesh) { mesh.normals = computeVertexNormals(mesh.vertices, mesh.triangles); }

double millimetresPerUnit(const std::string& units) {
    if (units == "mm") return 1.0;
    if (units == "cm") return 10.0;
    if (units == "m") return 1000.0;
    throw InvalidInputError("unknown mesh units '" + units + "' (expected mm, cm or m)");
}

}  // namespace wrinkle
