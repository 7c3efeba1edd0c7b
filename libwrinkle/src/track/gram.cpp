// The weight fit's Gram matrix J^T J (gram.hpp). Built for the baseline x86-64 ISA, with
// an AVX2 + FMA kernel chosen at run time: Eigen's float product with SSE2 took about a
// third of the 57-shape tracker's weight-fit time (perf, track_bench --real).
#include "gram.hpp"

#include <algorithm>
#include <vector>

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define WRINKLE_GRAM_AVX2 1
#include <immintrin.h>
#endif

namespace wrinkle::track_detail {

using RowMapF = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0, Eigen::OuterStride<>>;

void addGramLowerEigen(const float* a, int rows, int cols, int stride, Eigen::MatrixXf& G) {
    if (rows <= 0 || cols <= 0) return;
    const RowMapF A(a, rows, cols, Eigen::OuterStride<>(stride));
    G.selfadjointView<Eigen::Lower>().rankUpdate(A.transpose());
}

#ifdef WRINKLE_GRAM_AVX2
namespace {

constexpr int kChunkRows = 64;  // 64 rows of 63 floats: 16 KB, in L1 for all the tiles of a chunk

// Rows [0, n) of a (a chunk) into the 16 x 4 tiles of buf (ld x ld, column-major) whose
// rows are a0 .. a0 + 15 and whose columns are the 4-blocks b0 <= a0 + 15 (the lower triangle
// and the diagonal blocks' upper corners, ignored later). kTail: a0 + 16 > cols, masked loads.
template <bool kTail>
__attribute__((target("avx2,fma"))) void gramRowBlock(const float* a, int n, int cols, int stride, int a0, float* buf,
                                                       int ld) {
    alignas(32) int lane0[8], lane1[8];
    for (int k = 0; k < 8; ++k) lane0[k] = a0 + k < cols ? -1 : 0, lane1[k] = a0 + 8 + k < cols ? -1 : 0;
    const __m256i m0 = _mm256_load_si256(reinterpret_cast<const __m256i*>(lane0));
    const __m256i m1 = _mm256_load_si256(reinterpret_cast<const __m256i*>(lane1));
    const int bEnd = std::min(a0 + 16, cols);
    for (int b0 = 0; b0 < bEnd; b0 += 4) {
        const int i0 = b0, i1 = std::min(b0 + 1, cols - 1), i2 = std::min(b0 + 2, cols - 1), i3 = std::min(b0 + 3, cols - 1);
        float* g = buf + a0 + static_cast<long>(b0) * ld;
        __m256 c00 = _mm256_loadu_ps(g), c01 = _mm256_loadu_ps(g + 8);
        __m256 c10 = _mm256_loadu_ps(g + ld), c11 = _mm256_loadu_ps(g + ld + 8);
        __m256 c20 = _mm256_loadu_ps(g + 2 * ld), c21 = _mm256_loadu_ps(g + 2 * ld + 8);
        __m256 c30 = _mm256_loadu_ps(g + 3 * ld), c31 = _mm256_loadu_ps(g + 3 * ld + 8);
        const float* p = a;
        for (int r = 0; r < n; ++r, p += stride) {
            const __m256 x0 = kTail ? _mm256_maskload_ps(p + a0, m0) : _mm256_loadu_ps(p + a0);
            const __m256 x1 = kTail ? _mm256_maskload_ps(p + a0 + 8, m1) : _mm256_loadu_ps(p + a0 + 8);
            __m256 s = _mm256_broadcast_ss(p + i0);
            c00 = _mm256_fmadd_ps(s, x0, c00), c01 = _mm256_fmadd_ps(s, x1, c01);
            s = _mm256_broadcast_ss(p + i1);
            c10 = _mm256_fmadd_ps(s, x0, c10), c11 = _mm256_fmadd_ps(s, x1, c11);
            s = _mm256_broadcast_ss(p + i2);
            c20 = _mm256_fmadd_ps(s, x0, c20), c21 = _mm256_fmadd_ps(s, x1, c21);
            s = _mm256_broadcast_ss(p + i3);
            c30 = _mm256_fmadd_ps(s, x0, c30), c31 = _mm256_fmadd_ps(s, x1, c31);
        }
        _mm256_storeu_ps(g, c00), _mm256_storeu_ps(g + 8, c01);
        _mm256_storeu_ps(g + ld, c10), _mm256_storeu_ps(g + ld + 8, c11);
        _mm256_storeu_ps(g + 2 * ld, c20), _mm256_storeu_ps(g + 2 * ld + 8, c21);
        _mm256_storeu_ps(g + 3 * ld, c30), _mm256_storeu_ps(g + 3 * ld + 8, c31);
    }
}

bool cpuHasAvx2Fma() {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

}  // namespace

bool gramUsesAvx2() {
    static const bool has = cpuHasAvx2Fma();
    return has;
}

void addGramLower(const float* a, int rows, int cols, int stride, Eigen::MatrixXf& G) {
    if (!gramUsesAvx2()) return addGramLowerEigen(a, rows, cols, stride, G);
    if (rows <= 0 || cols <= 0) return;
    const int ld = (cols + 15) / 16 * 16;
    thread_local std::vector<float> buf;
    buf.assign(static_cast<size_t>(ld) * ld, 0.f);
    for (int r0 = 0; r0 < rows; r0 += kChunkRows) {
        const float* chunk = a + static_cast<long>(r0) * stride;
        const int n = std::min(kChunkRows, rows - r0);
        for (int a0 = 0; a0 < cols; a0 += 16) {
            if (a0 + 16 <= cols) gramRowBlock<false>(chunk, n, cols, stride, a0, buf.data(), ld);
            else gramRowBlock<true>(chunk, n, cols, stride, a0, buf.data(), ld);
        }
    }
    for (int b = 0; b < cols; ++b)
        for (int i = b; i < cols; ++i) G(i, b) += buf[static_cast<size_t>(i) + static_cast<size_t>(b) * ld];
}
#else
bool gramUsesAvx2() { return false; }
void addGramLower(const float* a, int rows, int cols, int stride, Eigen::MatrixXf& G) {
    addGramLowerEigen(a, rows, cols, stride, G);
}
#endif

}  // namespace wrinkle::track_detail
