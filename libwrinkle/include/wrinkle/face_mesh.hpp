/// \file face_mesh.hpp
/// The face mesh type shared by every module: Eigen vertex positions, triangles,
/// per-corner UVs (OBJ-style separate UV indices) and optional per-vertex normals.
#pragma once

#include <Eigen/Core>
#include <string>

namespace wrinkle {

/// A triangle mesh with optional UVs. Quads are triangulated on read.
/// Units are kept as read ("mm", "cm", "m" or "unknown"); convert at the edges.
struct FaceMesh {
    Eigen::MatrixX3d vertices;   ///< #V x 3 positions, in `units`
    Eigen::MatrixX3i triangles;  ///< #F x 3 vertex indices, counter-clockwise seen from outside
    Eigen::MatrixX2d uvs;        ///< #UV x 2 texture coordinates (u right, v up, [0,1]); may be empty
    Eigen::MatrixX3i uvTriangles;///< #F x 3 indices into `uvs` (per-corner UVs); empty when no UVs
    Eigen::MatrixX3d normals;    ///< #V x 3 unit per-vertex normals; may be empty
    std::string units = "unknown";

    int numVertices() const { return static_cast<int>(vertices.rows()); }
    int numTriangles() const { return static_cast<int>(triangles.rows()); }
    bool hasUvs() const { return uvs.rows() > 0 && uvTriangles.rows() == triangles.rows(); }
    bool hasNormals() const { return normals.rows() == vertices.rows() && normals.rows() > 0; }

    /// Throws InvalidInputError (prefixed by `what`, e.g. a file name) when the mesh
    /// is empty, has non-finite coordinates or out-of-range indices.
    void validate(const std::string& what = "mesh") const;
};

/// Area-weighted per-vertex unit normals (zero-area neighbourhoods get (0,0,1)).
Eigen::MatrixX3d computeVertexNormals(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles);

/// Fills mesh.normals with computeVertexNormals.
void updateNormals(FaceMesh& mesh);

/// Millimetres per mesh unit for a units string ("mm" 1, "cm" 10, "m" 1000);
/// throws InvalidInputError for "unknown" or anything else.
double millimetresPerUnit(const std::string& units);

}  // namespace wrinkle
