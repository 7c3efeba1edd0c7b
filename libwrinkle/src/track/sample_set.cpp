// The rig vertices a tracker stage works on (tracker_impl.hpp).
#include <algorithm>
#include <random>

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

#include "tracker_impl.hpp"

namespace wrinkle::track_detail {

void SampleSet::build(const Rig& rig, const Eigen::MatrixX3d& normalsAll, std::vector<int> idx, double s) {
    index = std::move(idx);
    const int S = static_cast<int>(index.size()), n = rig.numShapes();
    neutral.resize(3 * S);
    deltas.resize(3 * S, n);
    normals.resize(S);
    positions.resize(S);
    haveAlpha = false;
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
    // The same weights as the last call (the frame's work region, then the weight fit's first
    // round, both at the last frame's weights): the positions are already these.
    if (haveAlpha && alpha.size() == lastAlpha.size() && (alpha.array() == lastAlpha.array()).all()) return;
    lastAlpha = alpha;
    haveAlpha = true;
    Eigen::VectorXf p = neutral;
    if (alpha.size() > 0) p.noalias() += deltas * alpha.cast<float>();
    for (size_t j = 0; j < positions.size(); ++j) positions[j] = p.segment<3>(3 * j);
}

void LandmarkSet::build(const Rig& rig) { build(rig, rig.landmarkVertices); }

void LandmarkSet::build(const Rig& rig, const std::vector<int>& vertices) {
    const int L = static_cast<int>(vertices.size()), n = rig.numShapes();
    neutral.resize(3, L);
    shapes.assign(L, {});
    deltas.assign(L, Eigen::Matrix3Xd());
    for (int l = 0; l < L; ++l) {
        const int v = vertices[l];
        neutral.col(l) = rig.neutral.vertices.row(v).transpose();
        for (int i = 0; i < n; ++i)
            if (rig.deltas[i].row(v).squaredNorm() > 0) shapes[l].push_back(i);
        deltas[l].resize(3, static_cast<Eigen::Index>(shapes[l].size()));
        for (size_t k = 0; k < shapes[l].size(); ++k)
            deltas[l].col(static_cast<Eigen::Index>(k)) = rig.deltas[shapes[l][k]].row(v).transpose();
    }
}

namespace {
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define WRINKLE_RUNS_AVX2 1
const bool kHaveAvx2 = __builtin_cpu_supports("avx2");
// y += a x, eight at a time (no FMA: the product and the sum rounded apart, like Eigen's SSE2
// packets and the scalar tail).
__attribute__((target("avx2"))) void axpyAvx2(float a, const float* x, float* y, int n) {
    const __m256 av = _mm256_set1_ps(a);
    int k = 0;
    for (; k + 8 <= n; k += 8) _mm256_storeu_ps(y + k, _mm256_add_ps(_mm256_loadu_ps(y + k), _mm256_mul_ps(av, _mm256_loadu_ps(x + k))));
    for (; k < n; ++k) y[k] += a * x[k];
}
#endif
}  // namespace

void ColumnRuns::axpy(int i, float a, const Eigen::MatrixXf& m, Eigen::VectorXf& e) const {
#ifdef WRINKLE_RUNS_AVX2
    if (kHaveAvx2) {
        const float* col = m.col(i).data();
        for (const auto& r : runs[i]) axpyAvx2(a, col + r.first, e.data() + r.first, r.second - r.first);
        return;
    }
#endif
    for (const auto& r : runs[i]) e.segment(r.first, r.second - r.first).noalias() += a * m.col(i).segment(r.first, r.second - r.first);
}

void ColumnRuns::build(const Eigen::MatrixXf& m, int gap) {
    const int rows = static_cast<int>(m.rows());
    runs.assign(static_cast<size_t>(m.cols()), {});
    for (Eigen::Index i = 0; i < m.cols(); ++i) {
        auto& out = runs[static_cast<size_t>(i)];
        for (int r = 0; r < rows; ++r) {
            if (m(r, i) == 0.f) continue;
            if (!out.empty() && r - out.back().second < gap) out.back().second = r + 1;
            else out.emplace_back(r, r + 1);
        }
    }
}

std::vector<int> subsample(std::vector<int> all, int count, unsigned seed) {
    if (count <= 0 || static_cast<int>(all.size()) <= count) return all;
    std::mt19937 rng(seed);
    std::shuffle(all.begin(), all.end(), rng);
    all.resize(count);
    std::sort(all.begin(), all.end());
    return all;
}

}  // namespace wrinkle::track_detail
