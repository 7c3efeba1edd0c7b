// The compact binary face model (.wfm): writer and checked reader.
#include "wrinkle/model/face_model_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle {

namespace {

constexpr char kMagic[8] = {'W', 'R', 'K', 'L', 'F', 'W', 'F', 'M'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 72;
constexpr uint32_t kMaxVertices = 2000000, kMaxShapes = 4096, kMaxNameBytes = 1 << 20;

struct Header {
    uint32_t version = kVersion, vertices = 0, triangles = 0, uvs = 0, expressions = 0, identities = 0, landmarks = 0,
             rigid = 0, nameBytes = 0;
    char units[8] = {};
    uint64_t payloadBytes = 0, checksum = 0;
    uint32_t detectorLandmarks = 0;
};

uint64_t fnv1a(const char* p, size_t n) {
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(p[i]);
        h *= 1099511628211ull;
    }
    return h;
}

template <typename T>
void put(std::string& s, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));  // the library targets little-endian machines (x86-64, arm64)
    s.append(b, sizeof(T));
}

uint64_t payloadSize(const Header& h) {
    const uint64_t V = h.vertices, shapes = uint64_t(h.expressions) + h.identities;
    return 12 * V + 8 * uint64_t(h.uvs) + 24 * uint64_t(h.triangles) + 4 * (uint64_t(h.landmarks) + h.rigid + h.detectorLandmarks) +
           shapes * (4 + 6 * V) + h.nameBytes;
}

/// Reads little-endian values from the payload, bounds already checked against its size.
class Cursor {
public:
    Cursor(const char* p, size_t n) : p_(p), end_(p + n) {}
    template <typename T>
    T get() {
        T v;
        std::memcpy(&v, p_, sizeof(T));
        p_ += sizeof(T);
        return v;
    }
    const char* here() const { return p_; }
    void skip(size_t n) { p_ += n; }
    bool atEnd() const { return p_ == end_; }

private:
    const char* p_;
    const char* end_;
};

void putShape(std::string& s, const Eigen::MatrixX3d& d) {
    const double m = d.size() ? d.cwiseAbs().maxCoeff() : 0.0;
    const float scale = float(m > 0 ? m : 1.0);
    put(s, scale);
    for (Eigen::Index i = 0; i < d.rows(); ++i)
        for (int c = 0; c < 3; ++c) {
            const long q = std::lround(double(d(i, c)) / double(scale) * 32767.0);
            put(s, int16_t(std::clamp(q, -32767L, 32767L)));
        }
}

Eigen::MatrixX3d getShape(Cursor& c, int V, const std::string& what, const std::string& shape) {
    const float scale = c.get<float>();
    if (!std::isfinite(scale) || !(scale > 0))
        throw InvalidInputError(fileMessage(what, "shape '" + shape + "' has a bad scale"));
    Eigen::MatrixX3d d(V, 3);
    const double k = double(scale) / 32767.0;
    for (int i = 0; i < V; ++i)
        for (int j = 0; j < 3; ++j) d(i, j) = k * c.get<int16_t>();
    return d;
}

}  // namespace

void writeFaceModel(const std::string& path, const FaceModel& model) {
    model.validate(path);
    const FaceMesh& n = model.rig.neutral;
    Header h;
    h.vertices = uint32_t(n.numVertices());
    h.triangles = uint32_t(n.numTriangles());
    h.uvs = n.hasUvs() ? uint32_t(n.uvs.rows()) : 0;
    h.expressions = uint32_t(model.rig.numShapes());
    h.identities = uint32_t(model.numIdentityModes());
    h.landmarks = uint32_t(model.rig.landmarkVertices.size());
    h.rigid = uint32_t(model.rig.rigidVertices.size());
    h.detectorLandmarks = uint32_t(model.detectorLandmarkVertices.size());
    if (n.units.size() >= sizeof h.units) throw InvalidInputError(path + ": units name too long");
    std::memcpy(h.units, n.units.data(), n.units.size());
    std::string names;
    for (const auto& s : model.rig.names) names += s + "\n";
    for (const auto& s : model.identityNames) names += s + "\n";
    h.nameBytes = uint32_t(names.size());

    std::string p;
    p.reserve(size_t(payloadSize(h)));
    for (int i = 0; i < n.numVertices(); ++i)
        for (int c = 0; c < 3; ++c) put(p, float(n.vertices(i, c)));
    for (uint32_t i = 0; i < h.uvs; ++i)
        for (int c = 0; c < 2; ++c) put(p, float(n.uvs(i, c)));
    for (int f = 0; f < n.numTriangles(); ++f)
        for (int c = 0; c < 3; ++c) put(p, uint32_t(n.triangles(f, c)));
    for (int f = 0; f < n.numTriangles(); ++f)
        for (int c = 0; c < 3; ++c) put(p, uint32_t(h.uvs ? n.uvTriangles(f, c) : 0));
    for (int v : model.rig.landmarkVertices) put(p, uint32_t(v));
    for (int v : model.rig.rigidVertices) put(p, uint32_t(v));
    for (int v : model.detectorLandmarkVertices) put(p, uint32_t(v));
    for (const auto& d : model.rig.deltas) putShape(p, d);
    for (const auto& d : model.identityModes) putShape(p, d);
    p += names;
    h.payloadBytes = p.size();
    h.checksum = fnv1a(p.data(), p.size());

    std::string file(kMagic, sizeof kMagic);
    for (uint32_t v : {h.version, h.vertices, h.triangles, h.uvs, h.expressions, h.identities, h.landmarks, h.rigid,
                       h.nameBytes})
        put(file, v);
    file.append(h.units, sizeof h.units);
    put(file, h.payloadBytes);
    put(file, h.checksum);
    put(file, h.detectorLandmarks);
    file += p;
    writeAtomically(path, [&](const std::string& tmp) {
        std::ofstream os(tmp, std::ios::binary);
        os.write(file.data(), std::streamsize(file.size()));
        if (!os) throw IoError(fileMessage(path, "cannot write"));
    });
}

FaceModel parseFaceModel(const std::string& bytes, const std::string& what) {
    if (bytes.size() < kHeaderBytes)
        throw InvalidInputError(fileMessage(what, "truncated face model: " + std::to_string(bytes.size()) +
                                                      " bytes, shorter than the 72-byte header"));
    if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
        throw InvalidInputError(fileMessage(what, "not a libwrinkle face model (.wfm): wrong magic"));
    Cursor hc(bytes.data() + sizeof kMagic, kHeaderBytes - sizeof kMagic);
    Header h;
    for (uint32_t* v : {&h.version, &h.vertices, &h.triangles, &h.uvs, &h.expressions, &h.identities, &h.landmarks,
                        &h.rigid, &h.nameBytes})
        *v = hc.get<uint32_t>();
    std::memcpy(h.units, hc.here(), sizeof h.units);
    hc.skip(sizeof h.units);
    h.payloadBytes = hc.get<uint64_t>();
    h.checksum = hc.get<uint64_t>();
    h.detectorLandmarks = hc.get<uint32_t>();
    if (h.version != kVersion)
        throw InvalidInputError(fileMessage(what, "face model version " + std::to_string(h.version) + ", expected " +
                                                      std::to_string(kVersion)));
    if (h.vertices < 3 || h.vertices > kMaxVertices || h.triangles < 1 || h.triangles > 4 * kMaxVertices ||
        h.uvs > 4 * kMaxVertices || h.expressions > kMaxShapes || h.identities > kMaxShapes ||
        h.landmarks > h.vertices || h.rigid > h.vertices || h.nameBytes > kMaxNameBytes ||
        (h.detectorLandmarks != 0 && h.detectorLandmarks != 68))
        throw InvalidInputError(fileMessage(what, "face model header counts out of range"));
    if (h.payloadBytes != payloadSize(h))
        throw InvalidInputError(fileMessage(what, "face model header inconsistent: payload " +
                                                      std::to_string(h.payloadBytes) + " bytes, counts need " +
                                                      std::to_string(payloadSize(h))));
    const uint64_t expected = kHeaderBytes + h.payloadBytes;
    if (bytes.size() < expected)
        throw InvalidInputError(fileMessage(what, "truncated face model: " + std::to_string(bytes.size()) + " of " +
                                                      std::to_string(expected) + " bytes"));
    if (bytes.size() > expected)
        throw InvalidInputError(fileMessage(what, "face model has " + std::to_string(bytes.size() - expected) +
                                                      " trailing bytes"));
    const char* payload = bytes.data() + kHeaderBytes;
    if (fnv1a(payload, size_t(h.payloadBytes)) != h.checksum)
        throw InvalidInputError(fileMessage(what, "face model checksum mismatch (the file was altered or damaged)"));

    Cursor c(payload, size_t(h.payloadBytes));
    FaceModel m;
    m.name = what;
    FaceMesh& n = m.rig.neutral;
    n.units = std::string(h.units, strnlen(h.units, sizeof h.units));
    const int V = int(h.vertices), F = int(h.triangles);
    n.vertices.resize(V, 3);
    for (int i = 0; i < V; ++i)
        for (int k = 0; k < 3; ++k) n.vertices(i, k) = c.get<float>();
    n.uvs.resize(h.uvs, 2);
    for (int i = 0; i < int(h.uvs); ++i)
        for (int k = 0; k < 2; ++k) n.uvs(i, k) = c.get<float>();
    auto index = [&](uint32_t v, uint32_t limit, const char* kind) {
        if (v >= limit) throw InvalidInputError(fileMessage(what, std::string(kind) + " index out of range"));
        return int(v);
    };
    n.triangles.resize(F, 3);
    for (int f = 0; f < F; ++f)
        for (int k = 0; k < 3; ++k) n.triangles(f, k) = index(c.get<uint32_t>(), h.vertices, "triangle");
    n.uvTriangles.resize(h.uvs ? F : 0, 3);
    for (int f = 0; f < F; ++f)
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = c.get<uint32_t>();
            if (h.uvs) n.uvTriangles(f, k) = index(v, h.uvs, "UV triangle");
        }
    for (uint32_t i = 0; i < h.landmarks; ++i) m.rig.landmarkVertices.push_back(index(c.get<uint32_t>(), h.vertices, "landmark"));
    for (uint32_t i = 0; i < h.rigid; ++i) m.rig.rigidVertices.push_back(index(c.get<uint32_t>(), h.vertices, "rigid vertex"));
    for (uint32_t i = 0; i < h.detectorLandmarks; ++i)
        m.detectorLandmarkVertices.push_back(index(c.get<uint32_t>(), h.vertices, "detector landmark"));
    // names sit at the end of the payload
    std::vector<std::string> names;
    {
        std::string all(payload + h.payloadBytes - h.nameBytes, h.nameBytes);
        std::istringstream is(all);
        for (std::string s; std::getline(is, s);) names.push_back(s);
    }
    if (names.size() != size_t(h.expressions) + h.identities)
        throw InvalidInputError(fileMessage(what, std::to_string(names.size()) + " shape names for " +
                                                      std::to_string(h.expressions + h.identities) + " shapes"));
    for (uint32_t i = 0; i < h.expressions; ++i) {
        m.rig.names.push_back(names[i]);
        m.rig.deltas.push_back(getShape(c, V, what, names[i]));
    }
    for (uint32_t i = 0; i < h.identities; ++i) {
        m.identityNames.push_back(names[h.expressions + i]);
        m.identityModes.push_back(getShape(c, V, what, names[h.expressions + i]));
    }
    c.skip(h.nameBytes);
    if (!c.atEnd()) throw InvalidInputError(fileMessage(what, "face model payload layout mismatch"));
    updateNormals(n);
    m.validate(what);
    return m;
}

FaceModel readFaceModel(const std::string& path) {
    std::ifstream is(path, std::ios::binary);
    if (!is) throw IoError(fileMessage(path, "cannot open the face model"));
    is.seekg(0, std::ios::end);
    const std::streamoff size = is.tellg();
    if (size < 0) throw IoError(fileMessage(path, "cannot read the face model"));
    if (size > std::streamoff(1) << 31) throw InvalidInputError(fileMessage(path, "face model larger than 2 GB"));
    is.seekg(0);
    std::string bytes(size_t(size), '\0');
    is.read(bytes.data(), size);
    if (!is) throw IoError(fileMessage(path, "cannot read the face model"));
    return parseFaceModel(bytes, path);
}

}  // namespace wrinkle
