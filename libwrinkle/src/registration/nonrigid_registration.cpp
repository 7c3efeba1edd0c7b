#include "wrinkle/geometry/rigid_align.hpp"
#include "wrinkle/registration/nonrigid_registration.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <queue>
#include <set>
#include <sstream>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/closest_point.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"

namespace wrinkle {

std::string NonrigidRegistrationResult::report() const {
    std::ostringstream s;
    s << "nonrigid registration: " << numClusters << " clusters, " << iterations << " iterations"
      << (converged ? " (converged)" : " (iteration limit)") << ", rms " << initialRms << " -> " << finalRms
      << " (inliers " << inlierRms << "), " << seconds << " s";
    return s.str();
}

std::vector<int> clusterByNormalVariation(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, int clusters,
                                          double normalVariation) {
    const int nv = static_cast<int>(V.rows());
    if (nv == 0) return {};
    const Eigen::MatrixX3d N = computeVertexNormals(V, F);
    const auto nb = vertexNeighbours(F, nv);
    std::vector<std::vector<std::pair<int, double>>> graph(nv);
    for (int i = 0; i < nv; ++i)
        for (int j : nb[i]) {
            const double angle = std::acos(std::clamp(N.row(i).dot(N.row(j)), -1.0, 1.0));
            graph[i].emplace_back(j, (V.row(i) - V.row(j)).norm() * (1.0 + normalVariation * angle));
        }
    const int k = std::max(1, std::min(clusters, nv));
    std::vector<double> dist(nv, std::numeric_limits<double>::infinity());
    std::vector<int> label(nv, -1);
    using Item = std::pair<double, int>;
    auto grow = [&](int seed, int id) {
        std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
        dist[seed] = 0;
        label[seed] = id;
        pq.emplace(0.0, seed);
        while (!pq.empty()) {
            const auto [d, v] = pq.top();
            pq.pop();
            if (d > dist[v]) continue;
            for (const auto& [w, c] : graph[v])
                if (d + c < dist[w]) {
                    dist[w] = d + c;
                    label[w] = id;
                    pq.emplace(dist[w], w);
                }
        }
    };
    // Farthest-point seeding: each new seed is the vertex farthest (in the metric) from all seeds;
    // unreachable vertices (other components) have infinite distance and are seeded first.
    int seed = 0;
    for (int c = 0; c < k; ++c) {
        grow(seed, c);
        seed = static_cast<int>(std::max_element(dist.begin(), dist.end()) - dist.begin());
        if (dist[seed] == 0) break;
    }
    return label;
}

namespace {
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return m;
}


double median(std::vector<double> v) {
    if (v.empty()) return 0;
    const size_t m = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + m, v.end());
    return v[m];
}

struct Influence {
    int cluster;
    double weight;
};
}  // namespace

NonrigidRegistrationResult registerNonrigid(const FaceMesh& source, const FaceMesh& target,
                                            const NonrigidRegistrationOptions& opt,
                                            const std::vector<RegistrationLandmark>& landmarks,
                                            const ProgressCallback& progress) {
    const auto t0 = std::chrono::steady_clock::now();
    source.validate("registration source");
    target.validate("registration target");
    if (opt.clusters < 1) throw InvalidInputError("registration: clusters must be >= 1");
    if (opt.iterations < 0) throw InvalidInputError("registration: iterations must be >= 0");
    if (opt.smoothness < 0 || opt.landmarkWeight < 0 || opt.robust < 0 || opt.normalVariation < 0)
        throw InvalidInputError("registration: weights must be >= 0");
    const int nv = source.numVertices();
    if (opt.sharedConnectivity && target.numVertices() != nv)
        throw InvalidInputError("registration: shared connectivity needs equal vertex counts (source " +
                                std::to_string(nv) + ", target " + std::to_string(target.numVertices()) + ")");
    for (const auto& l : landmarks)
        if (l.vertex < 0 || l.vertex >= nv || !l.target.allFinite())
            throw InvalidInputError("registration: landmark vertex " + std::to_string(l.vertex) + " is out of range");

    const Eigen::MatrixX3d& X = source.vertices;
    NonrigidRegistrationResult res;
    res.cluster = clusterByNormalVariation(X, source.triangles, opt.clusters, opt.normalVariation);
    const int C = *std::max_element(res.cluster.begin(), res.cluster.end()) + 1;
    res.numClusters = C;

    // Cluster centroids, radii and adjacency.
    std::vector<Eigen::Vector3d> g(C, Eigen::Vector3d::Zero());
    std::vector<int> count(C, 0);
    for (int i = 0; i < nv; ++i) {
        g[res.cluster[i]] += X.row(i).transpose();
        ++count[res.cluster[i]];
    }
    for (int c = 0; c < C; ++c) g[c] /= std::max(1, count[c]);
    double r2 = 0;
    for (int i = 0; i < nv; ++i) r2 += (X.row(i).transpose() - g[res.cluster[i]]).squaredNorm();
    const double sigma = std::max(1e-12, std::sqrt(r2 / nv));  // rms cluster radius
    std::vector<std::set<int>> adj(C);
    const auto nb = vertexNeighbours(source.triangles, nv);
    for (int i = 0; i < nv; ++i)
        for (int j : nb[i])
            if (res.cluster[i] != res.cluster[j]) adj[res.cluster[i]].insert(res.cluster[j]);
    std::vector<std::pair<int, int>> pairs;
    for (int c = 0; c < C; ++c)
        for (int d : adj[c]) pairs.emplace_back(c, d);  // both directions

    // Blend weights: own cluster + adjacent clusters, Gaussian in distance to the centroid.
    std::vector<std::vector<Influence>> infl(nv);
    for (int i = 0; i < nv; ++i) {
        const int own = res.cluster[i];
        auto add = [&](int c) {
            const double d2 = (X.row(i).transpose() - g[c]).squaredNorm();
            infl[i].push_back({c, std::exp(-d2 / (2 * sigma * sigma))});
        };
        add(own);
        for (int d : adj[own]) add(d);
        std::sort(infl[i].begin(), infl[i].end(), [](const Influence& a, const Influence& b) { return a.weight > b.weight; });
        if (infl[i].size() > 6) infl[i].resize(6);
        double s = 0;
        for (const auto& f : infl[i]) s += f.weight;
        for (auto& f : infl[i]) f.weight = s > 0 ? f.weight / s : (f.cluster == own ? 1.0 : 0.0);
    }

    // Parameters.
    std::vector<Eigen::Matrix3d> R(C, Eigen::Matrix3d::Identity());
    std::vector<Eigen::Vector3d> t(C, Eigen::Vector3d::Zero());
    if (opt.initialRigid && (opt.sharedConnectivity || landmarks.size() >= 3)) {
        Eigen::MatrixX3d A, B;
        if (opt.sharedConnectivity) {
            A = X;
            B = target.vertices;
        } else {
            A.resize(landmarks.size(), 3);
            B.resize(landmarks.size(), 3);
            for (size_t l = 0; l < landmarks.size(); ++l) {
                A.row(l) = X.row(landmarks[l].vertex);
                B.row(l) = landmarks[l].target.transpose();
            }
        }
        const Eigen::Isometry3d T = rigidAlign(A, B);
        for (int c = 0; c < C; ++c) {
            R[c] = T.linear();
            t[c] = T * g[c] - g[c];
        }
    }
    std::unique_ptr<MeshClosestPoint> cp;
    if (!opt.sharedConnectivity) cp = std::make_unique<MeshClosestPoint>(target.vertices, target.triangles);

    auto deform = [&](const std::vector<Eigen::Matrix3d>& Rs, const std::vector<Eigen::Vector3d>& ts, int i) {
        Eigen::Vector3d x = Eigen::Vector3d::Zero();
        const Eigen::Vector3d xi = X.row(i).transpose();
        for (const auto& f : infl[i]) x += f.weight * (Rs[f.cluster] * (xi - g[f.cluster]) + g[f.cluster] + ts[f.cluster]);
        return x;
    };
    Eigen::MatrixX3d Y = opt.sharedConnectivity ? target.vertices : Eigen::MatrixX3d(nv, 3);
    Eigen::VectorXd rho = Eigen::VectorXd::Ones(nv);
    const double wData = 1.0 / nv;
    const double wSmooth = pairs.empty() ? 0.0 : opt.smoothness / pairs.size();
    const double wLand = landmarks.empty() ? 0.0 : opt.landmarkWeight / landmarks.size();
    auto energy = [&](const std::vector<Eigen::Matrix3d>& Rs, const std::vector<Eigen::Vector3d>& ts) {
        double e = 0;
        for (int i = 0; i < nv; ++i) e += wData * rho[i] * (deform(Rs, ts, i) - Y.row(i).transpose()).squaredNorm();
        for (const auto& [c, d] : pairs)
            e += wSmooth * (Rs[c] * (g[d] - g[c]) + g[c] + ts[c] - g[d] - ts[d]).squaredNorm();
        for (const auto& l : landmarks) e += wLand * (deform(Rs, ts, l.vertex) - l.target).squaredNorm();
        return e;
    };
    auto dataRms = [&](const std::vector<Eigen::Matrix3d>& Rs, const std::vector<Eigen::Vector3d>& ts,
                       std::vector<double>* norms) {
        double s = 0;
        if (norms) norms->resize(nv);
        for (int i = 0; i < nv; ++i) {
            const double n = (deform(Rs, ts, i) - Y.row(i).transpose()).norm();
            s += n * n;
            if (norms) (*norms)[i] = n;
        }
        return std::sqrt(s / nv);
    };
    auto updateCorrespondences = [&] {
        if (opt.sharedConnectivity) return;
        for (int i = 0; i < nv; ++i) Y.row(i) = cp->query(deform(R, t, i)).point.transpose();
    };

    updateCorrespondences();
    std::vector<double> norms;
    res.initialRms = dataRms(R, t, &norms);
    const int P = 6 * C;
    double lambda = 1e-4;
    for (int it = 0; it < opt.iterations; ++it) {
        reportProgress(progress, "registration", static_cast<double>(it) / std::max(1, opt.iterations));
        updateCorrespondences();
        dataRms(R, t, &norms);
        if (opt.robust > 0) {  // Tukey biweight on the residual norm, IRLS
            const double scale = 1.4826 * median(norms);
            const double cut = opt.robust * scale;
            for (int i = 0; i < nv; ++i) {
                if (!(cut > 0)) {
                    rho[i] = 1;
                    continue;
                }
                const double u = norms[i] / cut;
                rho[i] = u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
            }
        }
        const double e0 = energy(R, t);
        Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P);
        Eigen::VectorXd b = Eigen::VectorXd::Zero(P);
        auto addPoint = [&](int i, const Eigen::Vector3d& target3, double a) {
            if (a <= 0) return;
            const auto& inf = infl[i];
            const int k = static_cast<int>(inf.size());
            Eigen::MatrixXd J(3, 6 * k);
            const Eigen::Vector3d xi = X.row(i).transpose();
            for (int q = 0; q < k; ++q) {
                const int c = inf[q].cluster;
                J.block<3, 3>(0, 6 * q) = -inf[q].weight * skew(R[c] * (xi - g[c]));
                J.block<3, 3>(0, 6 * q + 3) = inf[q].weight * Eigen::Matrix3d::Identity();
            }
            const Eigen::Vector3d r = deform(R, t, i) - target3;
            const Eigen::MatrixXd JtJ = a * J.transpose() * J;
            const Eigen::VectorXd Jtr = a * J.transpose() * r;
            for (int p = 0; p < k; ++p) {
                b.segment<6>(6 * inf[p].cluster) += Jtr.segment<6>(6 * p);
                for (int q = 0; q < k; ++q)
                    H.block<6, 6>(6 * inf[p].cluster, 6 * inf[q].cluster) += JtJ.block<6, 6>(6 * p, 6 * q);
            }
        };
        for (int i = 0; i < nv; ++i) addPoint(i, Y.row(i).transpose(), wData * rho[i]);
        for (const auto& l : landmarks) addPoint(l.vertex, l.target, wLand);
        for (const auto& [c, d] : pairs) {
            Eigen::Matrix<double, 3, 9> J;  // [omega_c, t_c, t_d]
            J.block<3, 3>(0, 0) = -skew(R[c] * (g[d] - g[c]));
            J.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity();
            J.block<3, 3>(0, 6) = -Eigen::Matrix3d::Identity();
            const Eigen::Vector3d r = R[c] * (g[d] - g[c]) + g[c] + t[c] - g[d] - t[d];
            const Eigen::Matrix<double, 9, 9> JtJ = wSmooth * J.transpose() * J;
            const Eigen::Matrix<double, 9, 1> Jtr = wSmooth * J.transpose() * r;
            const int ic = 6 * c, idd = 6 * d;
            H.block<6, 6>(ic, ic) += JtJ.block<6, 6>(0, 0);
            H.block<6, 3>(ic, idd + 3) += JtJ.block<6, 3>(0, 6);
            H.block<3, 6>(idd + 3, ic) += JtJ.block<3, 6>(6, 0);
            H.block<3, 3>(idd + 3, idd + 3) += JtJ.block<3, 3>(6, 6);
            b.segment<6>(ic) += Jtr.segment<6>(0);
            b.segment<3>(idd + 3) += Jtr.segment<3>(6);
        }
        // Levenberg-Marquardt loop: damp until the energy decreases.
        bool accepted = false;
        const double diagScale = std::max(1e-30, H.diagonal().maxCoeff());
        for (int tries = 0; tries < 8 && !accepted; ++tries) {
            Eigen::MatrixXd A = H;
            for (int p = 0; p < P; ++p) A(p, p) += lambda * (H(p, p) + 1e-9 * diagScale);
            const Eigen::SparseMatrix<double> As = A.sparseView(1e-300);
            Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(As);
            if (ldlt.info() != Eigen::Success) {
                lambda *= 10;
                continue;
            }
            const Eigen::VectorXd delta = -ldlt.solve(b);
            if (!delta.allFinite()) {
                lambda *= 10;
                continue;
            }
            std::vector<Eigen::Matrix3d> R2 = R;
            std::vector<Eigen::Vector3d> t2 = t;
            for (int c = 0; c < C; ++c) {
                const Eigen::Vector3d w = delta.segment<3>(6 * c);
                const double angle = w.norm();
                if (angle > 0) R2[c] = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() * R[c];
                t2[c] += delta.segment<3>(6 * c + 3);
            }
            const double e1 = energy(R2, t2);
            if (e1 <= e0) {
                R.swap(R2);
                t.swap(t2);
                lambda = std::max(1e-9, lambda * 0.3);
                accepted = true;
                res.energy = e1;
            } else {
                lambda *= 10;
            }
        }
        res.iterations = it + 1;
        if (!accepted) break;
        const double rel = (e0 - res.energy) / std::max(1e-300, e0);
        if (rel < opt.tolerance) {
            res.converged = true;
            break;
        }
    }
    updateCorrespondences();
    res.vertices.resize(nv, 3);
    for (int i = 0; i < nv; ++i) res.vertices.row(i) = deform(R, t, i).transpose();
    res.finalRms = dataRms(R, t, &norms);
    double s = 0;
    int n = 0;
    for (int i = 0; i < nv; ++i)
        if (rho[i] > 0.5) {
            s += norms[i] * norms[i];
            ++n;
        }
    res.inlierRms = n ? std::sqrt(s / n) : 0.0;
    res.transforms.resize(C);
    for (int c = 0; c < C; ++c) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = R[c];
        T.translation() = g[c] + t[c] - R[c] * g[c];
        res.transforms[c] = T;
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    reportProgress(progress, "registration", 1.0);
    return res;
}

}  // namespace wrinkle
