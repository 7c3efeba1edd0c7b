// Mesh I/O. OBJ is parsed and written here (exact per-corner UVs, fast, strict
// error messages); PLY and OFF are parsed strictly by ply_off_reader.cpp and
// written through OpenMesh.
#include "wrinkle/io/mesh_io.hpp"

// OpenMesh's property containers trip GCC 12's -Wmaybe-uninitialized when
// inlined here (a false positive inside OpenMesh headers).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// OpenMesh's IO header must come before the mesh kernel.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "wrinkle/error.hpp"
#include "ply_off_reader.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle {
namespace {

std::string lowerExtension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext;
}

bool parseDouble(const char*& p, const char* end, double& out) {
    while (p < end && (*p == ' ' || *p == '\t')) ++p;
    if (p >= end) return false;
    // std::from_chars for double is available in GCC 11+.
    auto r = std::from_chars(p, end, out);
    if (r.ec != std::errc()) return false;
    p = r.ptr;
    return true;
}

// Resolves an OBJ index (1-based, negative = relative to the end) to 0-based.
bool resolveIndex(long long raw, long long count, int& out) {
    long long i = raw > 0 ? raw - 1 : count + raw;
    if (raw == 0 || i < 0 || i >= count) return false;
    out = static_cast<int>(i);
    return true;
}

FaceMesh readObj(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(fileMessage(path, "cannot open mesh file"));
    std::vector<double> V, UV;
    std::vector<int> F, FT;
    bool anyFaceWithoutUv = false, anyFaceWithUv = false;
    std::string line;
    long long lineNo = 0;
    std::vector<long long> fv, ft;
    auto fail = [&](const std::string& what) {
        throw InvalidInputError(fileMessage(path, "line " + std::to_string(lineNo) + ": " + what));
    };
    while (std::getline(in, line)) {
        ++lineNo;
        const char* p = line.data();
        const char* end = p + line.size();
        while (p < end && (*p == ' ' || *p == '\t')) ++p;
        if (p + 1 >= end || *p == '#') continue;
        if (p[0] == 'v' && (p[1] == ' ' || p[1] == '\t')) {
            p += 2;
            double x, y, z;
            if (!parseDouble(p, end, x) || !parseDouble(p, end, y) || !parseDouble(p, end, z)) fail("malformed vertex");
            V.insert(V.end(), {x, y, z});
            if (static_cast<long long>(V.size() / 3) > kMaxMeshElements) fail("too many vertices");
        } else if (p[0] == 'v' && p[1] == 't') {
            p += 2;
            double u, v;
            if (!parseDouble(p, end, u) || !parseDouble(p, end, v)) fail("malformed texture coordinate");
            UV.insert(UV.end(), {u, v});
        } else if (p[0] == 'f' && (p[1] == ' ' || p[1] == '\t')) {
            p += 2;
            fv.clear();
            ft.clear();
            while (p < end) {
                while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
                if (p >= end) break;
                long long vi = 0, ti = 0;
                auto r = std::from_chars(p, end, vi);
                if (r.ec != std::errc()) fail("malformed face");
                p = r.ptr;
                bool hasT = false;
                if (p < end && *p == '/') {
                    ++p;
                    if (p < end && *p != '/') {
                        auto r2 = std::from_chars(p, end, ti);
                        if (r2.ec != std::errc()) fail("malformed face texture index");
                        p = r2.ptr;
                        hasT = true;
                    }
                    if (p < end && *p == '/') {  // normal index: skipped
                        ++p;
                        long long ni;
                        auto r3 = std::from_chars(p, end, ni);
                        if (r3.ec == std::errc()) p = r3.ptr;
                    }
                }
                fv.push_back(vi);
                ft.push_back(hasT ? ti : 0);
                if (p < end && !(*p == ' ' || *p == '\t' || *p == '\r')) fail("malformed face");
            }
            if (fv.size() < 3) fail("face with fewer than 3 vertices");
            const bool withUv = std::all_of(ft.begin(), ft.end(), [](long long t) { return t != 0; });
            (withUv ? anyFaceWithUv : anyFaceWithoutUv) = true;
            const long long nv = static_cast<long long>(V.size() / 3), nt = static_cast<long long>(UV.size() / 2);
            std::vector<int> iv(fv.size()), it(fv.size(), 0);
            for (size_t k = 0; k < fv.size(); ++k) {
                if (!resolveIndex(fv[k], nv, iv[k]))
                    fail("face refers to vertex " + std::to_string(fv[k]) + " (only " + std::to_string(nv) + " so far)");
                if (withUv && !resolveIndex(ft[k], nt, it[k]))
                    fail("face refers to texture coordinate " + std::to_string(ft[k]) + " (only " + std::to_string(nt) + ")");
            }
            for (size_t k = 1; k + 1 < fv.size(); ++k) {  // fan triangulation
                F.insert(F.end(), {iv[0], iv[k], iv[k + 1]});
                FT.insert(FT.end(), {it[0], it[k], it[k + 1]});
            }
            if (static_cast<long long>(F.size() / 3) > kMaxMeshElements) fail("too many faces");
        }
    }
    if (in.bad()) throw IoError(fileMessage(path, "read error"));
    FaceMesh m;
    m.vertices = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(V.data(), V.size() / 3, 3);
    m.triangles = Eigen::Map<Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>(F.data(), F.size() / 3, 3);
    if (anyFaceWithUv && !anyFaceWithoutUv && !UV.empty()) {
        m.uvs = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>(UV.data(), UV.size() / 2, 2);
        m.uvTriangles = Eigen::Map<Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>(FT.data(), FT.size() / 3, 3);
    }
    return m;
}

// Text of an OBJ file, built in a memory buffer with std::to_chars (the shortest
// representation that reads back to the same double: exact, and about 4x faster and
// 40 % smaller than printf's %.17g) and written in a few large chunks.
class ObjText {
public:
    explicit ObjText(std::FILE* f) : f_(f) { buf_.resize(kChunk + kSlack); }
    void text(const char* s) {
        while (*s) buf_[n_++] = *s++;
    }
    void number(double v) {
        const auto r = std::to_chars(buf_.data() + n_, buf_.data() + buf_.size(), v);
        n_ = static_cast<size_t>(r.ptr - buf_.data());
    }
    void number(int v) {
        const auto r = std::to_chars(buf_.data() + n_, buf_.data() + buf_.size(), v);
        n_ = static_cast<size_t>(r.ptr - buf_.data());
    }
    void put(char c) { buf_[n_++] = c; }
    /// Call after each line: writes the buffer out once it holds a chunk (a line is
    /// far shorter than kSlack, so the next line always fits).
    void endLine() {
        buf_[n_++] = '\n';
        if (n_ >= kChunk) flush();
    }
    void flush() {
        if (n_ > 0 && std::fwrite(buf_.data(), 1, n_, f_) != n_ && err_ == 0) err_ = errno ? errno : EIO;
        n_ = 0;
    }
    int error() const { return err_; }

private:
    static constexpr size_t kChunk = size_t(4) << 20, kSlack = 4096;
    std::FILE* f_;
    std::vector<char> buf_;
    size_t n_ = 0;
    int err_ = 0;
};

void writeObj(const std::string& path, const FaceMesh& m) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) throw IoError(fileMessage(path, "cannot open for writing"));
    ObjText out(f);
    const std::string header = "# libwrinkle mesh, units: " + m.units.substr(0, 64);
    out.text(header.c_str());
    out.endLine();
    for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
        out.put('v');
        for (int k = 0; k < 3; ++k) out.put(' '), out.number(m.vertices(i, k));
        out.endLine();
    }
    const bool uv = m.hasUvs();
    if (uv)
        for (Eigen::Index i = 0; i < m.uvs.rows(); ++i) {
            out.text("vt");
            for (int k = 0; k < 2; ++k) out.put(' '), out.number(m.uvs(i, k));
            out.endLine();
        }
    for (Eigen::Index t = 0; t < m.triangles.rows(); ++t) {
        out.put('f');
        for (int k = 0; k < 3; ++k) {
            out.put(' ');
            out.number(m.triangles(t, k) + 1);
            if (uv) out.put('/'), out.number(m.uvTriangles(t, k) + 1);
        }
        out.endLine();
    }
    out.flush();
    int err = out.error() ? out.error() : (std::ferror(f) ? errno : 0);
    if (std::fclose(f) != 0 && err == 0) err = errno ? errno : EIO;
    if (err) throw IoError(fileMessage(path, std::string("write failed: ") + std::strerror(err)));
}

// Double-precision points so that PLY/OFF keep what the mesh holds.
struct DoubleTraits : public OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

void writeWithOpenMesh(const std::string& path, const FaceMesh& m) {
    OmMesh om;
    std::vector<OmMesh::VertexHandle> vh(m.vertices.rows());
    for (Eigen::Index i = 0; i < m.vertices.rows(); ++i)
        vh[i] = om.add_vertex(OmMesh::Point(m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2)));
    for (Eigen::Index t = 0; t < m.triangles.rows(); ++t) {
        auto fh = om.add_face(vh[m.triangles(t, 0)], vh[m.triangles(t, 1)], vh[m.triangles(t, 2)]);
        if (!fh.is_valid())
            throw InvalidInputError(fileMessage(path, "face " + std::to_string(t) +
                                                          " is non-manifold; PLY/OFF output needs a manifold mesh (use .obj)"));
    }
    OpenMesh::IO::Options opt = OpenMesh::IO::Options::Default;
    if (lowerExtension(path) == ".ply") opt += OpenMesh::IO::Options::Binary;
    // OpenMesh stores float positions; binary PLY keeps them exactly as floats.
    if (!OpenMesh::IO::write_mesh(om, path, opt, 17)) throw IoError(fileMessage(path, "cannot write mesh"));
    // OpenMesh does not report failed writes (a full disk gives a short file): read it back.
    bool complete = false;
    try {
        const FaceMesh back = detail::readPlyOrOff(path, lowerExtension(path) == ".ply");
        complete = back.numVertices() == m.numVertices() && back.numTriangles() == m.numTriangles();
    } catch (const Error&) {
    }
    if (!complete) throw IoError(fileMessage(path, "write failed: the file is incomplete (no space left on the device?)"));
}

}  // namespace

FaceMesh readMesh(const std::string& path, const std::string& units) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw IoError(fileMessage(path, "mesh file not found"));
    const std::string ext = lowerExtension(path);
    FaceMesh m;
    if (ext == ".obj")
        m = readObj(path);
    else if (ext == ".ply" || ext == ".off")
        m = detail::readPlyOrOff(path, ext == ".ply");
    else
        throw InvalidInputError(fileMessage(path, "unsupported mesh format '" + ext + "' (use .obj, .ply or .off)"));
    m.units = units;
    m.validate(path);
    // every face collapsed (zero area): nothing downstream can use it
    double area = 0;
    for (Eigen::Index t = 0; t < m.triangles.rows() && area == 0; ++t) {
        const Eigen::RowVector3d a = m.vertices.row(m.triangles(t, 0)), b = m.vertices.row(m.triangles(t, 1)),
                                 c = m.vertices.row(m.triangles(t, 2));
        area += (b - a).cross(c - a).norm();
    }
    if (!(area > 0))
        throw InvalidInputError(fileMessage(path, "degenerate mesh: all " + std::to_string(m.numTriangles()) +
                                                      " faces have zero area"));
    return m;
}

void writeMesh(const std::string& path, const FaceMesh& mesh) {
    mesh.validate(path);
    const std::string ext = lowerExtension(path);
    if (ext != ".obj" && ext != ".ply" && ext != ".off")
        throw InvalidInputError(fileMessage(path, "unsupported mesh format '" + ext + "' (use .obj, .ply or .off)"));
    writeAtomically(path, [&](const std::string& tmp) {
        if (ext == ".obj")
            writeObj(tmp, mesh);
        else
            writeWithOpenMesh(tmp, mesh);
    });
}

}  // namespace wrinkle
