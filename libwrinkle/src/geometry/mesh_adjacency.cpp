#include "wrinkle/geometry/mesh_adjacency.hpp"

#include <algorithm>
#include <deque>
#include <array>
#include <cstdint>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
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
    // edges as sorted 64-bit keys (smaller index high): an edge used once is a boundary
    // edge. A sorted vector instead of a std::map: 32-85 ms -> 15 ms on a 156k-face grid
    // (measured in one process, 3 repeats), which wrinkle-synth's smoothing pays per photo.
    std::vector<std::uint64_t> edges;
    edges.reserve(size_t(triangles.rows()) * 3);
    for (Eigen::Index f = 0; f < triangles.rows(); ++f)
        for (int k = 0; k < 3; ++k) {
            int a = triangles(f, k), b = triangles(f, (k + 1) % 3);
            if (a > b) std::swap(a, b);
            if (a < 0 || b >= numVertices) continue;  // out of range: not this function's to report
            edges.push_back((std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b));
        }
    std::sort(edges.begin(), edges.end());
    std::vector<bool> boundary(numVertices, false);
    for (size_t i = 0; i < edges.size();) {
        size_t j = i + 1;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        if (j - i == 1) boundary[edges[i] >> 32] = boundary[edges[i] & 0xffffffffu] = true;
        i = j;
    }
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

std::string MeshTopology::report() const {
    std::ostringstream s;
    auto item = [&](int n, const char* one, const char* many) {
        if (n == 0) return;
        if (s.tellp() > 0) s << ", ";
        s << n << ' ' << (n == 1 ? one : many);
    };
    item(nonManifoldEdges, "non-manifold edge", "non-manifold edges");
    item(nonManifoldVertices, "non-manifold vertex", "non-manifold vertices");
    item(duplicateTriangles, "duplicate triangle", "duplicate triangles");
    item(isolatedVertices, "isolated vertex", "isolated vertices");
    item(boundaryEdges, "boundary edge", "boundary edges");
    return s.tellp() > 0 ? s.str() : "closed manifold";
}

MeshTopology meshTopology(const Eigen::MatrixX3i& triangles, int numVertices) {
    MeshTopology t;
    const int nf = static_cast<int>(triangles.rows());
    std::map<std::pair<int, int>, int> edgeUse;
    std::set<std::array<int, 3>> seen;
    std::vector<std::vector<int>> incident(static_cast<size_t>(numVertices));
    for (int f = 0; f < nf; ++f) {
        std::array<int, 3> v{triangles(f, 0), triangles(f, 1), triangles(f, 2)};
        for (int k = 0; k < 3; ++k) {
            const int a = v[k], b = v[(k + 1) % 3];
            ++edgeUse[{std::min(a, b), std::max(a, b)}];
            incident[static_cast<size_t>(a)].push_back(f);
        }
        std::sort(v.begin(), v.end());
        if (!seen.insert(v).second) ++t.duplicateTriangles;
    }
    for (const auto& [e, n] : edgeUse) {
        if (n == 1) ++t.boundaryEdges;
        if (n >= 3) ++t.nonManifoldEdges;
    }
    // A vertex is manifold when its triangles form one fan: connected through
    // edges that contain the vertex. Union-find over the incident triangles.
    std::vector<int> parent;
    for (int v = 0; v < numVertices; ++v) {
        const auto& fs = incident[static_cast<size_t>(v)];
        if (fs.empty()) {
            ++t.isolatedVertices;
            continue;
        }
        parent.resize(fs.size());
        std::iota(parent.begin(), parent.end(), 0);
        auto find = [&](int i) {
            while (parent[i] != i) i = parent[i] = parent[parent[i]];
            return i;
        };
        std::map<int, int> firstWithOther;  // other vertex of an edge at v -> first triangle index in fs
        for (int i = 0; i < static_cast<int>(fs.size()); ++i)
            for (int k = 0; k < 3; ++k) {
                const int o = triangles(fs[i], k);
                if (o == v) continue;
                const auto [it, fresh] = firstWithOther.emplace(o, i);
                if (!fresh) parent[find(i)] = find(it->second);
            }
        int roots = 0;
        for (int i = 0; i < static_cast<int>(fs.size()); ++i) roots += find(i) == i;
        if (roots > 1) ++t.nonManifoldVertices;
    }
    return t;
}

}  // namespace wrinkle
