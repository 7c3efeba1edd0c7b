/// \file geometry/subdivision.hpp
/// 1-to-4 triangle subdivision that keeps UVs and the original vertex order:
/// uniform midpoint (linear: the surface does not change) or Loop (smooth), and
/// midpoint subdivision of a face subset with crack-free red-green closure
/// (neighbouring faces split into 2 or 3). Used to refine a face mesh where
/// wrinkles go (paper 3.3) and to build dense detail meshes from base meshes.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle {
/// How new midpoint vertices are placed.
enum class SubdivisionScheme {
    Midpoint,  ///< new vertices at edge midpoints, old vertices stay: exact same surface
    Loop,      ///< Loop (1987) masks for positions (boundary: cubic B-spline rule); UVs linear
};
/// Options of subdivide(): scheme, levels and which faces to split.
struct SubdivisionOptions {
    SubdivisionScheme scheme = SubdivisionScheme::Midpoint;
    int iterations = 1;  ///< number of 1-to-4 refinement rounds (each multiplies masked faces by 4)
};
/// What subdivide() returns: the refined mesh and where each new vertex and face came from.
struct SubdivisionResult {
    FaceMesh mesh;                   ///< refined mesh; vertices [0, #V_in) are the input vertices in order
                                     ///< (moved by Loop, unchanged by Midpoint), new vertices follow; normals empty
    std::vector<int> parentFace;     ///< per output triangle, the input triangle it lies in
    Eigen::MatrixX2i edgeParents;    ///< #V_out x 2: row v = (a, b) when v was created on edge (a, b) of the
                                     ///< last level's input, (v, v) for vertices that existed before it
    int addedVertices = 0;           ///< #V_out - #V_in
    std::string report() const;
};

/// Subdivides `mesh`. When `faceMask` is non-empty (#F entries), only masked
/// faces are split 1-to-4 (Midpoint only; faces next to them are split 1-to-2
/// or 1-to-3 so the mesh stays conforming) and children of masked faces stay
/// masked for the next iteration. UV seams are kept: per-corner UVs get their
/// own midpoints. Throws InvalidInputError for a bad mask size, negative
/// iterations, or a mask with the Loop scheme.
SubdivisionResult subdivide(const FaceMesh& mesh, const SubdivisionOptions& options = {},
                            const std::vector<bool>& faceMask = {});

/// Interpolates a per-vertex field of the input (#V_in x C) to one midpoint
/// subdivision level's output using result.edgeParents (average of the two
/// parents; exact for Midpoint with iterations == 1).
Eigen::MatrixXd interpolateToSubdivided(const SubdivisionResult& result, const Eigen::MatrixXd& perVertex);

}  // namespace wrinkle
