#include "ply_off_reader.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "wrinkle/error.hpp"
#include "wrinkle/io/mesh_io.hpp"

namespace wrinkle::detail {
namespace {

constexpr int kMaxPolygon = 1024;        // vertices in one face
constexpr int kMaxHeaderLines = 10000;

struct Reader {
    std::string path;
    std::vector<char> bytes;
    size_t pos = 0;

    [[noreturn]] void fail(const std::string& what) const { throw InvalidInputError(fileMessage(path, what)); }
    size_t remaining() const { return bytes.size() - pos; }

    bool line(std::string& out) {
        if (pos >= bytes.size()) return false;
        const size_t start = pos;
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
        out.assign(bytes.data() + start, pos - start);
        if (pos < bytes.size()) ++pos;
        if (!out.empty() && out.back() == '\r') out.pop_back();
        return true;
    }
    // Next whitespace-separated token (ASCII bodies).
    bool token(std::string& out) {
        while (pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
        if (pos >= bytes.size()) return false;
        const size_t start = pos;
        while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
        out.assign(bytes.data() + start, pos - start);
        return true;
    }
    double number() {
        std::string t;
        if (!token(t)) fail("truncated file (expected a number)");
        char* end = nullptr;
        const double v = std::strtod(t.c_str(), &end);
        if (end != t.c_str() + t.size() || t.empty()) fail("malformed number '" + t.substr(0, 40) + "'");
        return v;
    }
    long long integer() {
        const double v = number();
        if (v != std::floor(v) || std::abs(v) > 9e15) fail("expected an integer");
        return static_cast<long long>(v);
    }
};

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64, None };

Type plyType(const std::string& t) {
    if (t == "char" || t == "int8") return Type::I8;
    if (t == "uchar" || t == "uint8") return Type::U8;
    if (t == "short" || t == "int16") return Type::I16;
    if (t == "ushort" || t == "uint16") return Type::U16;
    if (t == "int" || t == "int32") return Type::I32;
    if (t == "uint" || t == "uint32") return Type::U32;
    if (t == "float" || t == "float32") return Type::F32;
    if (t == "double" || t == "float64") return Type::F64;
    return Type::None;
}
int typeSize(Type t) {
    switch (t) {
        case Type::I8: case Type::U8: return 1;
        case Type::I16: case Type::U16: return 2;
        case Type::I32: case Type::U32: case Type::F32: return 4;
        case Type::F64: return 8;
        default: return 0;
    }
}

struct Property {
    std::string name;
    Type type = Type::None;      // scalar type, or the list's item type
    Type countType = Type::None; // != None for lists
};
struct Element {
    std::string name;
    long long count = 0;
    std::vector<Property> props;
};

double readBinary(Reader& r, Type t, bool bigEndian) {
    const int n = typeSize(t);
    if (r.remaining() < static_cast<size_t>(n)) r.fail("truncated binary data");
    unsigned char b[8];
    std::memcpy(b, r.bytes.data() + r.pos, n);
    r.pos += n;
    const bool hostLittle = [] { const uint16_t x = 1; return *reinterpret_cast<const unsigned char*>(&x) == 1; }();
    if (bigEndian == hostLittle)
        for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    switch (t) {
        case Type::I8: { int8_t v; std::memcpy(&v, b, 1); return v; }
        case Type::U8: return b[0];
        case Type::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
        case Type::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
        case Type::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
        case Type::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
        case Type::F32: { float v; std::memcpy(&v, b, 4); return v; }
        case Type::F64: { double v; std::memcpy(&v, b, 8); return v; }
        default: r.fail("bad property type");
    }
}

void addPolygon(Reader& r, const std::vector<long long>& poly, long long nv, std::vector<int>& F) {
    if (poly.size() < 3) r.fail("face with fewer than 3 vertices");
    for (long long i : poly)
        if (i < 0 || i >= nv) r.fail("face refers to vertex " + std::to_string(i) + " (mesh has " + std::to_string(nv) + ")");
    for (size_t k = 1; k + 1 < poly.size(); ++k)
        F.insert(F.end(), {static_cast<int>(poly[0]), static_cast<int>(poly[k]), static_cast<int>(poly[k + 1])});
}

FaceMesh toMesh(std::vector<double>& V, std::vector<int>& F) {
    FaceMesh m;
    m.vertices = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(V.data(), V.size() / 3, 3);
    m.triangles = Eigen::Map<Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>(F.data(), F.size() / 3, 3);
    return m;
}

FaceMesh readPly(Reader& r) {
    std::string l;
    if (!r.line(l) || l != "ply") r.fail("not a PLY file (no 'ply' header)");
    std::string format;
    std::vector<Element> elements;
    bool ended = false;
    for (int n = 0; n < kMaxHeaderLines && r.line(l); ++n) {
        std::istringstream ss(l);
        std::string key;
        ss >> key;
        if (key == "format") {
            ss >> format;
        } else if (key == "element") {
            Element e;
            ss >> e.name >> e.count;
            if (!ss || e.count < 0 || e.count > kMaxMeshElements) r.fail("PLY element count out of range in '" + l + "'");
            elements.push_back(e);
        } else if (key == "property") {
            if (elements.empty()) r.fail("PLY property before any element");
            Property p;
            std::string type;
            ss >> type;
            if (type == "list") {
                std::string ct, it;
                ss >> ct >> it >> p.name;
                p.countType = plyType(ct);
                p.type = plyType(it);
                if (p.countType == Type::None || p.type == Type::None) r.fail("unknown PLY list type in '" + l + "'");
            } else {
                p.type = plyType(type);
                ss >> p.name;
                if (p.type == Type::None) r.fail("unknown PLY property type in '" + l + "'");
            }
            elements.back().props.push_back(p);
        } else if (key == "end_header") {
            ended = true;
            break;
        }
    }
    if (!ended) r.fail("truncated or corrupt PLY header (no end_header)");
    const bool ascii = format == "ascii", big = format == "binary_big_endian";
    if (!ascii && !big && format != "binary_little_endian") r.fail("unknown PLY format '" + format + "'");

    // Cheap size bound before allocating: every scalar takes >= 1 byte (binary:
    // its size; ASCII: a digit and a separator).
    long long minBytes = 0;
    for (const auto& e : elements)
        for (const auto& p : e.props)
            minBytes += e.count * (ascii ? 2 : typeSize(p.countType != Type::None ? p.countType : p.type));
    if (minBytes > static_cast<long long>(r.remaining())) r.fail("truncated PLY file (less data than declared elements)");

    std::vector<double> V;
    std::vector<int> F;
    long long nv = -1;
    bool sawFaces = false;
    std::vector<long long> poly;
    auto value = [&](Type t) { return ascii ? r.number() : readBinary(r, t, big); };
    for (const auto& e : elements) {
        const bool isVertex = e.name == "vertex", isFace = e.name == "face";
        int ix = -1, iy = -1, iz = -1, ilist = -1;
        for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
            const auto& p = e.props[k];
            if (p.countType == Type::None) {
                if (p.name == "x") ix = k;
                if (p.name == "y") iy = k;
                if (p.name == "z") iz = k;
            } else if (p.name == "vertex_indices" || p.name == "vertex_index") {
                ilist = k;
            }
        }
        if (isVertex) {
            if (ix < 0 || iy < 0 || iz < 0) r.fail("PLY vertex element lacks x, y or z");
            nv = e.count;
            V.reserve(static_cast<size_t>(3 * e.count));
        }
        if (isFace) {
            if (ilist < 0) r.fail("PLY face element lacks vertex_indices");
            if (nv < 0) r.fail("PLY faces come before vertices");
            sawFaces = true;
        }
        double xyz[3] = {0, 0, 0};
        for (long long i = 0; i < e.count; ++i) {
            for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
                const auto& p = e.props[k];
                if (p.countType != Type::None) {
                    const double c = value(p.countType);
                    if (c < 0 || c > kMaxPolygon || c != std::floor(c)) r.fail("PLY list length out of range");
                    poly.clear();
                    for (int j = 0; j < static_cast<int>(c); ++j) {
                        const double v = value(p.type);
                        // Range check before the cast (an out-of-range cast is undefined; found by fuzz_mesh).
                        if (v != std::floor(v) || std::abs(v) > 2147483647.0) r.fail("PLY vertex index is not a valid integer");
                        poly.push_back(static_cast<long long>(v));
                    }
                    if (isFace && k == ilist) addPolygon(r, poly, nv, F);
                } else {
                    const double v = value(p.type);
                    if (isVertex) {
                        if (k == ix) xyz[0] = v;
                        if (k == iy) xyz[1] = v;
                        if (k == iz) xyz[2] = v;
                    }
                }
            }
            if (isVertex) V.insert(V.end(), xyz, xyz + 3);
        }
    }
    if (nv <= 0 || !sawFaces) r.fail("PLY file has no vertices or no faces");
    return toMesh(V, F);
}

FaceMesh readOff(Reader& r) {
    std::string first;
    if (!r.token(first) || first.size() < 3 || first.compare(first.size() - 3, 3, "OFF") != 0)
        r.fail("not an OFF file (no 'OFF' header)");
    const long long nv = r.integer(), nf = r.integer();
    r.integer();  // edge count, unused
    if (nv <= 0 || nf <= 0) r.fail("OFF file declares no vertices or faces");
    if (nv > kMaxMeshElements || nf > kMaxMeshElements) r.fail("OFF file declares more elements than the limit");
    if ((3 * nv + 4 * nf) * 2 > static_cast<long long>(r.remaining())) r.fail("truncated OFF file");
    std::vector<double> V;
    V.reserve(static_cast<size_t>(3 * nv));
    std::string rest;
    for (long long i = 0; i < nv; ++i) {
        for (int c = 0; c < 3; ++c) V.push_back(r.number());
        r.line(rest);  // optional per-vertex colour etc.
    }
    std::vector<int> F;
    std::vector<long long> poly;
    for (long long f = 0; f < nf; ++f) {
        const long long n = r.integer();
        if (n < 3 || n > kMaxPolygon) r.fail("OFF face " + std::to_string(f) + " has " + std::to_string(n) + " vertices");
        poly.clear();
        for (long long j = 0; j < n; ++j) poly.push_back(r.integer());
        addPolygon(r, poly, nv, F);
        r.line(rest);  // optional per-face colour
    }
    return toMesh(V, F);
}

}  // namespace

FaceMesh readPlyOrOff(const std::string& path, bool isPly) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(fileMessage(path, "cannot open mesh file"));
    Reader r;
    r.path = path;
    r.bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) throw IoError(fileMessage(path, "read error"));
    return isPly ? readPly(r) : readOff(r);
}

}  // namespace wrinkle::detail
