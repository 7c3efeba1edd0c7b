#include "wrinkle/geometry/mesh_adjacency.hpp"

#include <algorithm>
#include <deque>
#include <map>
#include <utility>

namespace wrinkle {

std::vector<std::vector<int>> vertexNeighbours(const Eigen::MatrixX3i& triangles, int numVertices) {
    std::vector<std::vector<int>> nb(numVertices);
    for (Eigen::Index f = 0; f < triangles.rows(); ++f)
        for (int k = 0; k < 3; ++k) {
            const int a = triangles(f, k), b = triangles(f, (k + 1) % 3);
            nb[a].push_back(b);
            nb[b].push_back(a);
        }
    for (auto& l : nb) {
        std::sort(l.begin(), l.end());
        l.erase(std::unique(l.begin(), l.end()), l.end());
    }
    return nb;
}

std::vector<bool> boundaryVertices(const Eigen::MatrixX3i& triangles, int numVertices) {
    std::map<std::pair<int, int>, int> edgeUse;
    for (Eigen::Index f = 0; f < triangles.rows(); ++f)
        for (int k = 0; k < 3; ++k) {
            int a = triangles(f, k), b = triangles(f, (k + 1) % 3);
            if (a > b) std::swap(a, b);
            ++edgeUse[{a, b}];
        }
    std::vector<bool> boundary(numVertices, false);
    for (const auto& [e, n] : edgeUse)
        if (n == 1) boundary[e.first] = boundary[e.second] = true;
    return boundary;
}

std::vector<int> ringDistance(const std::vector<std::vector<int>>& neighbours, const std::vector<bool>& seed,
                              int maxRings) {
    const int nv = static_cast<int>(neighbours.size());
    std::vector<int> dist(nv, maxRings + 1);
    std::deque<int> queue;
    for (int v = 0; v < nv && v < static_cast<int>(seed.size()); ++v)
        if (seed[v]) {
            dist[v] = 0;
            queue.push_back(v);
        }
    while (!queue.empty()) {
        const int v = queue.front();
        queue.pop_front();
        if (dist[v] >= maxRings) continue;
        for (int w : neighbours[v])
            if (dist[w] > dist[v] + 1) {
                dist[w] = dist[v] + 1;
                queue.push_back(w);
            }
    }
    return dist;
}

Eigen::VectorXd featherWeights(const Eigen::MatrixX3i& triangles, int numVertices, const std::vector<bool>& mask,
                               int featherRings) {
    const auto nb = vertexNeighbours(triangles, numVertices);
    const int rings = std::max(0, featherRings);
    const auto d = ringDistance(nb, mask, rings);
    Eigen::VectorXd w(numVertices);
    for (int v = 0; v < numVertices; ++v)
        w[v] = d[v] > rings ? 0.0 : 1.0 - static_cast<double>(d[v]) / (rings + 1);
    return w;
}

}  // namespace wrinkle
