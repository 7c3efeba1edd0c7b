// Benchmark of the OBJ writer (writeMesh, .obj) on a mesh the size of wrinkle-synth run's
// wrinkled.obj on the Biden portrait (~250k vertices, per-corner UVs, computed doubles),
// against a baseline measured in the same run: the printf("%.17g") writer libwrinkle
// used before (kept here as the reference). Prints seconds, MB and the ratio.
// Usage: mesh_io_bench [REPEATS] [MESH.obj]   (a mesh with UVs, e.g. a wrinkled.obj; default: a
//        synthetic 500x500 grid with noisy computed coordinates)
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <random>
#include <string>

#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;

namespace {

// The writer before this benchmark existed: one fprintf per line, %.17g.
void printfObj(const std::string& path, const FaceMesh& m) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::exit(3);
    std::fprintf(f, "# libwrinkle mesh, units: %s\n", m.units.c_str());
    for (Eigen::Index i = 0; i < m.vertices.rows(); ++i)
        std::fprintf(f, "v %.17g %.17g %.17g\n", m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2));
    for (Eigen::Index i = 0; i < m.uvs.rows(); ++i) std::fprintf(f, "vt %.17g %.17g\n", m.uvs(i, 0), m.uvs(i, 1));
    for (Eigen::Index t = 0; t < m.triangles.rows(); ++t)
        std::fprintf(f, "f %d/%d %d/%d %d/%d\n", m.triangles(t, 0) + 1, m.uvTriangles(t, 0) + 1, m.triangles(t, 1) + 1,
                     m.uvTriangles(t, 1) + 1, m.triangles(t, 2) + 1, m.uvTriangles(t, 2) + 1);
    std::fclose(f);
}

FaceMesh gridMesh(int cols, int rows) {
    FaceMesh m;
    m.units = "cm";
    m.vertices.resize(cols * rows, 3);
    m.uvs.resize(cols * rows, 2);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> n(0.0, 0.01);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const int i = r * cols + c;
            const double u = c / double(cols - 1), v = r / double(rows - 1);
            m.vertices.row(i) << 16 * u - 8 + n(rng), 22 * v - 11 + n(rng), 9 * (1 - (2 * u - 1) * (2 * u - 1)) + n(rng);
            m.uvs.row(i) << u, v;
        }
    m.triangles.resize(2 * (cols - 1) * (rows - 1), 3);
    int t = 0;
    for (int r = 0; r + 1 < rows; ++r)
        for (int c = 0; c + 1 < cols; ++c) {
            const int a = r * cols + c;
            m.triangles.row(t++) << a, a + 1, a + cols;
            m.triangles.row(t++) << a + 1, a + cols + 1, a + cols;
        }
    m.uvTriangles = m.triangles;
    return m;
}

double seconds(const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
    const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
    const FaceMesh m = argc > 2 ? readMesh(argv[2], "cm") : gridMesh(500, 500);
    if (!m.hasUvs()) {
        std::fprintf(stderr, "mesh_io_bench: %s has no UVs\n", argv[2]);
        return 2;
    }
    const auto dir = std::filesystem::temp_directory_path() / ("mesh_io_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string a = (dir / "printf.obj").string(), b = (dir / "writeMesh.obj").string();
    double best0 = 1e9, best1 = 1e9;
    for (int k = 0; k < repeats; ++k) {
        best0 = std::min(best0, seconds([&] { printfObj(a, m); }));
        best1 = std::min(best1, seconds([&] { writeMesh(b, m); }));
    }
    const double mb0 = std::filesystem::file_size(a) / 1e6, mb1 = std::filesystem::file_size(b) / 1e6;
    const FaceMesh back = readMesh(b, "cm");
    const bool exact = back.vertices == m.vertices && back.uvs == m.uvs && back.triangles == m.triangles;
    std::printf("OBJ, %d vertices, %d triangles (best of %d)\n", m.numVertices(), m.numTriangles(), repeats);
    std::printf("  baseline printf %%.17g : %.3f s, %.1f MB\n", best0, mb0);
    std::printf("  writeMesh (to_chars)  : %.3f s, %.1f MB, reads back exactly: %s\n", best1, mb1, exact ? "yes" : "NO");
    std::printf("  ratio writeMesh / baseline: time %.2f, size %.2f\n", best1 / best0, mb1 / mb0);
    std::filesystem::remove_all(dir);
    return exact ? 0 : 1;
}
