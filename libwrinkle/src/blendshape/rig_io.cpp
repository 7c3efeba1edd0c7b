// Rig folder (OBJ per shape + manifest.json) read/write with validation.
#include "detail/fs_query.hpp"
#include "wrinkle/blendshape/rig_io.hpp"

#include <cctype>
#include <filesystem>
#include <set>

#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

namespace wrinkle {

namespace fs = std::filesystem;

namespace {

void checkName(const std::string& name, const std::string& what) {
    if (name.empty()) throw InvalidInputError(what + ": an expression has an empty name");
    if (name == "neutral") throw InvalidInputError(what + ": 'neutral' is reserved for the neutral shape");
    for (char c : name)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
            throw InvalidInputError(what + ": expression name '" + name + "' has characters outside [A-Za-z0-9_.-]");
}

std::vector<int> readIndexList(const nlohmann::json& m, const char* key, int nv, const std::string& path) {
    std::vector<int> out;
    if (!m.contains(key)) return out;
    if (!m[key].is_array()) throw InvalidInputError(fileMessage(path, std::string("'") + key + "' is not an array"));
    for (const auto& v : m[key]) {
        if (!v.is_number_integer()) throw InvalidInputError(fileMessage(path, std::string("'") + key + "' holds a non-integer"));
        const int i = v.get<int>();
        if (i < 0 || i >= nv)
            throw InvalidInputError(fileMessage(path, std::string(key) + " entry " + std::to_string(i) +
                                                          " is out of range (" + std::to_string(nv) + " vertices)"));
        out.push_back(i);
    }
    return out;
}

// One "wrinkled" entry of the manifest: the rig-topology shape (checked like an
// expression) and, when listed, the refined mesh.
WrinkledShape readWrinkled(const std::string& dir, const std::string& name, const nlohmann::json& w,
                           const FaceMesh& neutral, const std::string& path) {
    if (!w.is_object() || !w.contains("file") || !w["file"].is_string())
        throw InvalidInputError(fileMessage(path, "expression '" + name + "': 'wrinkled' needs a \"file\""));
    WrinkledShape s;
    s.name = name;
    const std::string file = dir + "/" + w["file"].get<std::string>();
    const FaceMesh x = readMesh(file, neutral.units);
    if (x.numVertices() != neutral.numVertices() || x.triangles != neutral.triangles)
        throw InvalidInputError(fileMessage(file, "wrinkled '" + name + "' does not share the neutral's topology (" +
                                                      std::to_string(x.numVertices()) + " vertices, the neutral " +
                                                      std::to_string(neutral.numVertices()) + ")"));
    s.vertices = x.vertices;
    if (w.contains("refinedFile") && w["refinedFile"].is_string()) {
        const std::string rfile = dir + "/" + w["refinedFile"].get<std::string>();
        s.refined = readMesh(rfile, neutral.units);
        if (s.refined.numVertices() < neutral.numVertices())
            throw InvalidInputError(fileMessage(rfile, "refined wrinkled '" + name + "' has fewer vertices than the neutral"));
    }
    if (w.contains("map")) {
        s.mapFiles = WrinkleMapFiles::fromJson(w["map"], dir, path);
        for (const std::string& f : {s.mapFiles.displacement, s.mapFiles.normal})
            if (!f.empty() && !detail::pathExists(f))
                throw IoError(fileMessage(f, "wrinkle map of '" + name + "' listed in " + path + " is missing"));
    }
    if (w.contains("record")) s.record = w["record"];
    return s;
}

}  // namespace

std::vector<WrinkleMap> readRigWrinkleMaps(const RigFolderInfo& info) {
    std::vector<WrinkleMap> maps;
    for (const auto& w : info.wrinkled) {
        if (!w.map.empty()) maps.push_back(w.map);
        else if (!w.mapFiles.empty()) maps.push_back(readWrinkleMap(w.mapFiles, w.name));
    }
    return maps;
}

Rig wrinkledRig(const Rig& smooth, const std::vector<WrinkledShape>& wrinkled) {
    Rig r = smooth;
    for (const auto& w : wrinkled) {
        const int k = r.find(w.name);
        if (k < 0) throw InvalidInputError("wrinkledRig: '" + w.name + "' is not an expression of the rig");
        if (w.vertices.rows() != r.numVertices())
            throw InvalidInputError("wrinkledRig: '" + w.name + "' has " + std::to_string(w.vertices.rows()) +
                                    " vertices, the rig " + std::to_string(r.numVertices()));
        r.deltas[k] = w.vertices - r.neutral.vertices;
    }
    r.validate("wrinkled rig");
    return r;
}

void writeRigFolder(const std::string& dir, const Rig& rig, const RigFolderInfo& info) {
    rig.validate("writeRigFolder");
    std::set<std::string> seen;
    for (const auto& n : rig.names) {
        checkName(n, "writeRigFolder");
        if (!seen.insert(n).second) throw InvalidInputError("writeRigFolder: expression '" + n + "' appears twice");
    }
    std::vector<const WrinkledShape*> wrinkled(rig.numShapes(), nullptr);
    for (const auto& w : info.wrinkled) {
        const int k = rig.find(w.name);
        if (k < 0) throw InvalidInputError("writeRigFolder: wrinkled shape '" + w.name + "' names no rig expression");
        if (w.vertices.rows() != rig.numVertices())
            throw InvalidInputError("writeRigFolder: wrinkled shape '" + w.name + "' has " +
                                    std::to_string(w.vertices.rows()) + " vertices, the rig " +
                                    std::to_string(rig.numVertices()));
        if (!w.vertices.allFinite()) throw InvalidInputError("writeRigFolder: wrinkled shape '" + w.name + "' has NaN");
        wrinkled[k] = &w;
    }
    ensureDirectory(dir);
    FaceMesh neutral = rig.neutral;
    neutral.normals.resize(0, 3);
    writeMesh(dir + "/neutral.obj", neutral);
    nlohmann::json exprs = nlohmann::json::array();
    for (int i = 0; i < rig.numShapes(); ++i) {
        FaceMesh e = neutral;
        e.vertices += rig.deltas[i];
        const std::string file = rig.names[i] + ".obj";
        writeMesh(dir + "/" + file, e);
        nlohmann::json ej{{"name", rig.names[i]}, {"file", file}};
        ej["source"] = i < static_cast<int>(info.sources.size()) ? info.sources[i] : std::string();
        if (const WrinkledShape* w = wrinkled[i]) {
            ensureDirectory(dir + "/wrinkled");
            nlohmann::json wj{{"file", "wrinkled/" + file}, {"record", w->record}};
            e.vertices = w->vertices;
            writeMesh(dir + "/" + wj["file"].get<std::string>(), e);
            if (w->refined.numVertices() > 0) {
                FaceMesh r = w->refined;
                r.normals.resize(0, 3);
                wj["refinedFile"] = "wrinkled/" + rig.names[i] + ".refined.obj";
                wj["refinedVertices"] = r.numVertices();
                writeMesh(dir + "/" + wj["refinedFile"].get<std::string>(), r);
            }
            if (!w->map.empty()) {
                WrinkleMapFiles mf = writeWrinkleMap(dir + "/wrinkled", rig.names[i], w->map, &rig.neutral);
                mf.displacement = "wrinkled/" + mf.displacement;
                if (!mf.normal.empty()) mf.normal = "wrinkled/" + mf.normal;
                wj["map"] = mf.toJson();
            }
            ej["wrinkled"] = wj;
        }
        for (const auto& [name, why] : info.wrinkledMissing)
            if (name == rig.names[i] && !wrinkled[i]) ej["wrinkledMissing"] = why;
        exprs.push_back(ej);
    }
    nlohmann::json m{{"format", "libwrinkle-rig"},
                     {"version", 1},
                     {"units", rig.neutral.units},
                     {"vertices", rig.numVertices()},
                     {"triangles", rig.neutral.numTriangles()},
                     {"neutral", {{"file", "neutral.obj"}, {"source", info.neutralSource}}},
                     {"expressions", exprs},
                     {"landmarkVertices", rig.landmarkVertices},
                     {"rigidVertices", rig.rigidVertices},
                     {"build", info.build},
                     {"provenance", provenance(info.tool)}};
    writeJson(dir + "/manifest.json", m);
}

Rig readRigFolder(const std::string& dir, RigFolderInfo* info) {
    if (!detail::isDirectory(dir)) throw IoError(fileMessage(dir, "rig folder not found"));
    std::string path = dir + "/manifest.json";
    const bool facelab = !detail::pathExists(path) && detail::pathExists(dir + "/rig.json");
    if (facelab) path = dir + "/rig.json";
    const nlohmann::json m = readJson(path);
    if (!m.is_object()) throw InvalidInputError(fileMessage(path, "not a JSON object"));
    requireKeys(m, {"units", "expressions"}, path);
    if (!m["units"].is_string()) throw InvalidInputError(fileMessage(path, "'units' is not a string"));
    const std::string units = m["units"].get<std::string>();
    RigFolderInfo inf;
    std::string neutralFile = "neutral.obj";
    if (m.contains("neutral")) {
        const auto& n = m["neutral"];
        if (n.is_string()) neutralFile = n.get<std::string>();
        else if (n.is_object() && n.contains("file") && n["file"].is_string()) {
            neutralFile = n["file"].get<std::string>();
            if (n.contains("source") && n["source"].is_string()) inf.neutralSource = n["source"].get<std::string>();
        } else
            throw InvalidInputError(fileMessage(path, "'neutral' must be a file name or {\"file\": ...}"));
    }
    Rig rig;
    const std::string neutralPath = dir + "/" + neutralFile;
    rig.neutral = readMesh(neutralPath, units);
    const int nv = rig.neutral.numVertices();
    if (m.contains("vertices") && m["vertices"].is_number_integer() && m["vertices"].get<int>() != nv)
        throw InvalidInputError(fileMessage(neutralPath, std::to_string(nv) + " vertices, the manifest says " +
                                                             std::to_string(m["vertices"].get<int>())));
    if (!m["expressions"].is_array()) throw InvalidInputError(fileMessage(path, "'expressions' is not an array"));
    std::set<std::string> seen;
    for (const auto& e : m["expressions"]) {
        std::string name, file, source;
        if (e.is_string()) {
            name = e.get<std::string>();
            file = name + ".obj";
        } else if (e.is_object() && e.contains("name") && e["name"].is_string()) {
            name = e["name"].get<std::string>();
            file = e.contains("file") && e["file"].is_string() ? e["file"].get<std::string>() : name + ".obj";
            if (e.contains("source") && e["source"].is_string()) source = e["source"].get<std::string>();
        } else {
            throw InvalidInputError(fileMessage(path, "an 'expressions' entry is neither a name nor {\"name\": ...}"));
        }
        checkName(name, path);
        if (!seen.insert(name).second) throw InvalidInputError(fileMessage(path, "expression '" + name + "' appears twice"));
        const std::string epath = dir + "/" + file;
        const FaceMesh x = readMesh(epath, units);
        if (x.numVertices() != nv)
            throw InvalidInputError(fileMessage(epath, "expression '" + name + "' has " + std::to_string(x.numVertices()) +
                                                           " vertices, the neutral " + neutralFile + " has " +
                                                           std::to_string(nv)));
        if (x.numTriangles() != rig.neutral.numTriangles() || x.triangles != rig.neutral.triangles)
            throw InvalidInputError(fileMessage(epath, "expression '" + name + "' does not share the neutral's triangles (" +
                                                           std::to_string(x.numTriangles()) + " vs " +
                                                           std::to_string(rig.neutral.numTriangles()) + ")"));
        rig.names.push_back(name);
        rig.deltas.push_back(x.vertices - rig.neutral.vertices);
        inf.sources.push_back(source);
        if (e.is_object() && e.contains("wrinkled")) inf.wrinkled.push_back(readWrinkled(dir, name, e["wrinkled"], rig.neutral, path));
        if (e.is_object() && e.contains("wrinkledMissing") && e["wrinkledMissing"].is_string())
            inf.wrinkledMissing.emplace_back(name, e["wrinkledMissing"].get<std::string>());
    }
    rig.landmarkVertices = readIndexList(m, "landmarkVertices", nv, path);
    rig.rigidVertices = readIndexList(m, "rigidVertices", nv, path);
    if (m.contains("build")) inf.build = m["build"];
    if (m.contains("provenance") && m["provenance"].is_object() && m["provenance"].contains("tool") &&
        m["provenance"]["tool"].is_string())
        inf.tool = m["provenance"]["tool"].get<std::string>();
    updateNormals(rig.neutral);
    rig.validate(path);
    if (info) *info = std::move(inf);
    return rig;
}

}  // namespace wrinkle
