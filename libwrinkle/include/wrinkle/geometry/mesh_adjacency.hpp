/// \file geometry/mesh_adjacency.hpp
/// Vertex adjacency of a triangle mesh: one-ring neighbours, boundary vertices
/// and ring (edge-hop) distances from a vertex set. Building blocks of Laplacian
/// smoothing, feathered masks and cluster growing.
#pragma once

#include <Eigen/Core>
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

}  // namespace wrinkle
