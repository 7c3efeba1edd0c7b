/// \file geometry/mesh_adjacency.hpp
/// Vertex adjacency of a triangle mesh: one-ring neighbours, boundary vertices
/// and ring (edge-hop) distances from a vertex set. Building blocks of Laplacian
/// smoothing, feathered masks and cluster growing.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace wrinkle {

/// Sorted, unique one-ring neighbours of every vertex (#V lists).
/// \param triangles  #F x 3 vertex indices (must be in range)
/// \param numVertices #V; isolated vertices get an empty list
std::vector<std::vector<int>> vertexNeighbours(const Eigen::MatrixX3i& triangles, int numVertices);

/// Per vertex: true when it lies on a boundary edge (an edge used by one triangle).
std::vector<bool> boundaryVertices(const Eigen::MatrixX3i& triangles, int numVertices);

/// Edge-hop distance from the nearest vertex with seed[v] true (0 on seeds),
/// capped at maxRings (vertices farther away get maxRings + 1).
std::vector<int> ringDistance(const std::vector<std::vector<int>>& neighbours, const std::vector<bool>& seed,
                              int maxRings);

/// Feathered per-vertex weights for restricting an operation to a region:
/// 1 on `mask` vertices, falling linearly to 0 over `featherRings` edge rings
/// outside it (weight = 1 - ring / (featherRings + 1)). Result is #V in [0, 1].
Eigen::VectorXd featherWeights(const Eigen::MatrixX3i& triangles, int numVertices, const std::vector<bool>& mask,
                               int featherRings);

/// Topology defects of a triangle soup. Every libwrinkle stage accepts them
/// (refinement splits an edge once however many faces share it, Loop masks fall
/// back to the midpoint there, smoothing uses one-rings), so the tools only
/// report them; a non-manifold scan is common and not an error.
struct MeshTopology {
    int boundaryEdges = 0;        ///< edges used by one triangle
    int nonManifoldEdges = 0;     ///< edges used by three or more triangles
    int nonManifoldVertices = 0;  ///< vertices whose triangles form two or more fans (bow-ties)
    int isolatedVertices = 0;     ///< vertices used by no triangle
    int duplicateTriangles = 0;   ///< triangles with the same three vertices as an earlier one
    bool manifold() const { return nonManifoldEdges == 0 && nonManifoldVertices == 0 && duplicateTriangles == 0; }
    std::string report() const;   ///< e.g. "2 non-manifold edges, 1 non-manifold vertex, 40 boundary edges"
};

/// Counts the defects of `triangles` (indices must be in range; see FaceMesh::validate).
MeshTopology meshTopology(const Eigen::MatrixX3i& triangles, int numVertices);

}  // namespace wrinkle
