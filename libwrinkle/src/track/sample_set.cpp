// The rig vertices a tracker stage works on (tracker_impl.hpp).
#include <algorithm>
#include <cmath>
#include <random>

#include "tracker_impl.hpp"

namespace wrinkle::track_detail {

void SampleSet::build(const Rig& rig, const Eigen::MatrixX3d& normalsAll, std::vector<int> idx, double s) {
    index = std::move(idx);
    const int S = static_cast<int>(index.size()), n = rig.numShapes();
    neutral.resize(3 * S);
    deltas.resize(3 * S, n);
    normals.resize(S);
    positions.resize(S);
    for (int j = 0; j < S; ++j) {
        const int v = index[j];
        for (int c = 0; c < 3; ++c) {
            neutral[3 * j + c] = static_cast<float>(s * rig.neutral.vertices(v, c));
            for (int i = 0; i < n; ++i) deltas(3 * j + c, i) = static_cast<float>(s * rig.deltas[i](v, c));
        }
        normals[j] = normalsAll.row(v).transpose().cast<float>();
    }
}

void SampleSet::update(const Eigen::VectorXd& alpha) {
    Eigen::VectorXf p = neutral;
    if (alpha.size() > 0) p.noalias() += deltas * alpha.cast<float>();
    for (size_t j = 0; j < positions.size(); ++j) positions[j] = p.segment<3>(3 * j);
}

std::vector<int> subsample(std::vector<int> all, int count, unsigned seed) {
    if (count <= 0 || static_cast<int>(all.size()) <= count) return all;
    std::mt19937 rng(seed);
    std::shuffle(all.begin(), all.end(), rng);
    all.resize(count);
    std::sort(all.begin(), all.end());
    return all;
}

std::vector<int> motionSubsample(const Rig& rig, int count, double fraction, double threshold, unsigned seed) {
    const int V = rig.numVertices(), n = rig.numShapes();
    std::vector<int> all(V);
    for (int v = 0; v < V; ++v) all[v] = v;
    if (count <= 0 || V <= count) return all;
    if (!(fraction > 0) || n == 0) return subsample(all, count, seed);
    std::mt19937 rng(seed);
    std::vector<char> taken(V, 0);
    std::vector<int> out;
    const int perShape = std::max(1, static_cast<int>(std::ceil(std::min(1.0, fraction) * count / n)));
    for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd mag = rig.deltas[i].rowwise().norm();
        const double top = mag.maxCoeff();
        if (!(top > 0)) continue;
        std::vector<int> cand;
        for (int v = 0; v < V; ++v)
            if (mag[v] >= threshold * top && !taken[v]) cand.push_back(v);
        std::shuffle(cand.begin(), cand.end(), rng);
        for (int k = 0; k < perShape && k < static_cast<int>(cand.size()); ++k) taken[cand[k]] = 1, out.push_back(cand[k]);
    }
    std::vector<int> rest;
    for (int v = 0; v < V; ++v)
        if (!taken[v]) rest.push_back(v);
    std::shuffle(rest.begin(), rest.end(), rng);
    for (size_t k = 0; static_cast<int>(out.size()) < count && k < rest.size(); ++k) out.push_back(rest[k]);
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace wrinkle::track_detail
