#include "wrinkle/geometry/subdivision.hpp"

#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"

namespace wrinkle {

std::string SubdivisionResult::report() const {
    std::ostringstream s;
    s << "subdivision: " << mesh.numVertices() << " vertices (+" << addedVertices << "), " << mesh.numTriangles()
      << " triangles";
    return s.str();
}

namespace {
struct PairHash {
    size_t operator()(const std::pair<int, int>& p) const {
        return std::hash<long long>()((static_cast<long long>(p.first) << 32) ^ static_cast<unsigned>(p.second));
    }
};
std::pair<int, int> key(int a, int b) { return a < b ? std::make_pair(a, b) : std::make_pair(b, a); }

struct Level {
    FaceMesh mesh;
    std::vector<int> parent;
    std::vector<bool> mask;
    Eigen::MatrixX2i edgeParents;
};

Level subdivideOnce(const FaceMesh& in, const std::vector<int>& parentIn, const std::vector<bool>& mask, bool loop) {
    const int nv = in.numVertices(), nf = in.numTriangles();
    const bool uv = in.hasUvs();
    const bool all = mask.empty();
    std::unordered_map<std::pair<int, int>, int, PairHash> edgeVertex, edgeUv;
    std::vector<std::pair<int, int>> newEdges;   // geometric parents of new vertices
    std::vector<std::pair<int, int>> newUvEdges;
    auto split = [&](int f) { return all || mask[f]; };
    // 1) new vertices on every edge of a split face
    for (int f = 0; f < nf; ++f) {
        if (!split(f)) continue;
        for (int k = 0; k < 3; ++k) {
            const auto e = key(in.triangles(f, k), in.triangles(f, (k + 1) % 3));
            if (edgeVertex.emplace(e, nv + static_cast<int>(newEdges.size())).second) newEdges.push_back(e);
        }
    }
    const int nuv = uv ? static_cast<int>(in.uvs.rows()) : 0;
    auto uvMid = [&](int f, int k) {
        const auto e = key(in.uvTriangles(f, k), in.uvTriangles(f, (k + 1) % 3));
        auto it = edgeUv.find(e);
        if (it != edgeUv.end()) return it->second;
        const int id = nuv + static_cast<int>(newUvEdges.size());
        edgeUv.emplace(e, id);
        newUvEdges.push_back(e);
        return id;
    };
    Level out;
    std::vector<std::array<int, 3>> tris, uvTris;
    tris.reserve(nf * (all ? 4 : 2));
    for (int f = 0; f < nf; ++f) {
        std::array<int, 3> v{in.triangles(f, 0), in.triangles(f, 1), in.triangles(f, 2)};
        std::array<int, 3> t{0, 0, 0}, m{-1, -1, -1}, mt{-1, -1, -1};
        if (uv) t = {in.uvTriangles(f, 0), in.uvTriangles(f, 1), in.uvTriangles(f, 2)};
        int nsplit = 0;
        for (int k = 0; k < 3; ++k) {
            auto it = edgeVertex.find(key(v[k], v[(k + 1) % 3]));
            if (it != edgeVertex.end()) {
                m[k] = it->second;
                if (uv) mt[k] = uvMid(f, k);
                ++nsplit;
            }
        }
        auto emit = [&](std::array<int, 3> a, std::array<int, 3> b) {
            tris.push_back(a);
            uvTris.push_back(b);
            out.parent.push_back(parentIn[f]);
            out.mask.push_back(split(f));
        };
        if (nsplit == 0) {
            emit(v, t);
        } else if (nsplit == 3) {
            emit({v[0], m[0], m[2]}, {t[0], mt[0], mt[2]});
            emit({m[0], v[1], m[1]}, {mt[0], t[1], mt[1]});
            emit({m[2], m[1], v[2]}, {mt[2], mt[1], t[2]});
            emit({m[0], m[1], m[2]}, {mt[0], mt[1], mt[2]});
        } else if (nsplit == 1) {
            int k = 0;
            while (m[k] < 0) ++k;
            const int a = k, b = (k + 1) % 3, c = (k + 2) % 3;
            emit({v[a], m[k], v[c]}, {t[a], mt[k], t[c]});
            emit({m[k], v[b], v[c]}, {mt[k], t[b], t[c]});
        } else {  // two split edges k and k+1; edge k+2 (v[k+2] -> v[k]) is whole
            int k = 0;
            while (!(m[k] >= 0 && m[(k + 1) % 3] >= 0)) ++k;
            const int a = k, b = (k + 1) % 3, c = (k + 2) % 3;
            emit({m[a], v[b], m[b]}, {mt[a], t[b], mt[b]});
            emit({v[a], m[a], m[b]}, {t[a], mt[a], mt[b]});
            emit({v[a], m[b], v[c]}, {t[a], mt[b], t[c]});
        }
    }
    FaceMesh& M = out.mesh;
    M.units = in.units;
    const int nNew = static_cast<int>(newEdges.size());
    M.vertices.resize(nv + nNew, 3);
    out.edgeParents.resize(nv + nNew, 2);
    for (int i = 0; i < nv; ++i) out.edgeParents.row(i) << i, i;
    for (int i = 0; i < nNew; ++i) out.edgeParents.row(nv + i) << newEdges[i].first, newEdges[i].second;
    if (!loop) {
        M.vertices.topRows(nv) = in.vertices;
        for (int i = 0; i < nNew; ++i)
            M.vertices.row(nv + i) = 0.5 * (in.vertices.row(newEdges[i].first) + in.vertices.row(newEdges[i].second));
    } else {
        // Loop masks. Opposite vertices of each edge and boundary flags from the input triangles.
        std::map<std::pair<int, int>, std::vector<int>> opposite;
        for (int f = 0; f < nf; ++f)
            for (int k = 0; k < 3; ++k)
                opposite[key(in.triangles(f, k), in.triangles(f, (k + 1) % 3))].push_back(in.triangles(f, (k + 2) % 3));
        const auto nb = vertexNeighbours(in.triangles, nv);
        std::vector<std::vector<int>> boundaryNb(nv);
        for (const auto& [e, opp] : opposite)
            if (opp.size() == 1) {
                boundaryNb[e.first].push_back(e.second);
                boundaryNb[e.second].push_back(e.first);
            }
        for (int i = 0; i < nv; ++i) {
            const Eigen::RowVector3d x = in.vertices.row(i);
            if (!boundaryNb[i].empty()) {
                if (boundaryNb[i].size() == 2)
                    M.vertices.row(i) = 0.75 * x + 0.125 * (in.vertices.row(boundaryNb[i][0]) + in.vertices.row(boundaryNb[i][1]));
                else
                    M.vertices.row(i) = x;  // non-manifold corner: keep
                continue;
            }
            const int n = static_cast<int>(nb[i].size());
            if (n == 0) {
                M.vertices.row(i) = x;
                continue;
            }
            const double beta = n > 3 ? 3.0 / (8.0 * n) : 3.0 / 16.0;
            Eigen::RowVector3d s = Eigen::RowVector3d::Zero();
            for (int j : nb[i]) s += in.vertices.row(j);
            M.vertices.row(i) = (1 - n * beta) * x + beta * s;
        }
        for (int i = 0; i < nNew; ++i) {
            const auto& e = newEdges[i];
            const auto& opp = opposite[e];
            const Eigen::RowVector3d a = in.vertices.row(e.first), b = in.vertices.row(e.second);
            if (opp.size() == 2)
                M.vertices.row(nv + i) = 0.375 * (a + b) + 0.125 * (in.vertices.row(opp[0]) + in.vertices.row(opp[1]));
            else
                M.vertices.row(nv + i) = 0.5 * (a + b);
        }
    }
    M.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (size_t i = 0; i < tris.size(); ++i) M.triangles.row(i) << tris[i][0], tris[i][1], tris[i][2];
    if (uv) {
        M.uvs.resize(nuv + static_cast<Eigen::Index>(newUvEdges.size()), 2);
        M.uvs.topRows(nuv) = in.uvs;
        for (size_t i = 0; i < newUvEdges.size(); ++i)
            M.uvs.row(nuv + i) = 0.5 * (in.uvs.row(newUvEdges[i].first) + in.uvs.row(newUvEdges[i].second));
        M.uvTriangles.resize(static_cast<Eigen::Index>(uvTris.size()), 3);
        for (size_t i = 0; i < uvTris.size(); ++i) M.uvTriangles.row(i) << uvTris[i][0], uvTris[i][1], uvTris[i][2];
    }
    return out;
}
}  // namespace

SubdivisionResult subdivide(const FaceMesh& mesh, const SubdivisionOptions& options, const std::vector<bool>& faceMask) {
    mesh.validate("subdivision input");
    if (options.iterations < 0) throw InvalidInputError("subdivision: iterations must be >= 0");
    if (!faceMask.empty() && static_cast<int>(faceMask.size()) != mesh.numTriangles())
        throw InvalidInputError("subdivision: face mask has " + std::to_string(faceMask.size()) + " entries, mesh has " +
                                std::to_string(mesh.numTriangles()) + " triangles");
    const bool loop = options.scheme == SubdivisionScheme::Loop;
    if (loop && !faceMask.empty()) throw InvalidInputError("subdivision: a face mask needs the Midpoint scheme");
    SubdivisionResult res;
    res.mesh = mesh;
    res.mesh.normals.resize(0, 3);
    res.parentFace.resize(mesh.numTriangles());
    for (int f = 0; f < mesh.numTriangles(); ++f) res.parentFace[f] = f;
    res.edgeParents.resize(mesh.numVertices(), 2);
    for (int i = 0; i < mesh.numVertices(); ++i) res.edgeParents.row(i) << i, i;
    std::vector<bool> mask = faceMask;
    for (int it = 0; it < options.iterations; ++it) {
        Level lv = subdivideOnce(res.mesh, res.parentFace, mask, loop);
        res.mesh = std::move(lv.mesh);
        res.parentFace = std::move(lv.parent);
        res.edgeParents = std::move(lv.edgeParents);
        if (!mask.empty()) mask = std::move(lv.mask);
    }
    res.addedVertices = res.mesh.numVertices() - mesh.numVertices();
    return res;
}

Eigen::MatrixXd interpolateToSubdivided(const SubdivisionResult& result, const Eigen::MatrixXd& perVertex) {
    const Eigen::Index n = result.edgeParents.rows();
    Eigen::MatrixXd out(n, perVertex.cols());
    for (Eigen::Index i = 0; i < n; ++i) {
        const int a = result.edgeParents(i, 0), b = result.edgeParents(i, 1);
        if (a >= perVertex.rows() || b >= perVertex.rows())
            throw InvalidInputError("interpolateToSubdivided: field has fewer rows than the previous level's vertices");
        out.row(i) = 0.5 * (perVertex.row(a) + perVertex.row(b));
    }
    return out;
}

}  // namespace wrinkle
