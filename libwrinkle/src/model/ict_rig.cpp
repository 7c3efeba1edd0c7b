// ICT-FaceKit face area as a Rig.
#include "detail/fs_query.hpp"
#include "wrinkle/model/ict_rig.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "wrinkle/error.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

namespace wrinkle {

namespace fs = std::filesystem;

Rig loadIctRig(const std::string& dir, const IctRigOptions& options) {
    if (!detail::isDirectory(dir)) throw IoError(fileMessage(dir, "ICT-FaceKit folder not found"));
    Rig rig;
    const std::string neutralPath = dir + "/generic_neutral_mesh.obj";
    rig.neutral = readMesh(neutralPath, "cm");
    std::vector<std::string> names = options.expressions;
    if (names.empty()) {
        for (const auto& e : fs::directory_iterator(dir)) {
            if (e.path().extension() != ".obj") continue;
            const std::string stem = e.path().stem().string();
            if (stem == "generic_neutral_mesh" || stem.rfind("identity", 0) == 0) continue;
            if (std::find(options.exclude.begin(), options.exclude.end(), stem) != options.exclude.end()) continue;
            names.push_back(stem);
        }
        std::sort(names.begin(), names.end());
    }
    for (const std::string& n : names) {
        const std::string path = dir + "/" + n + ".obj";
        const FaceMesh e = readMesh(path, "cm");
        if (e.numVertices() != rig.neutral.numVertices())
            throw InvalidInputError(fileMessage(path, std::to_string(e.numVertices()) + " vertices, the neutral has " +
                                                          std::to_string(rig.neutral.numVertices())));
        rig.names.push_back(n);
        rig.deltas.push_back(e.vertices - rig.neutral.vertices);
    }
    const std::string idxPath = dir + "/vertex_indices.json";
    const nlohmann::json j = readJson(idxPath);
    requireKeys(j, {"idx_to_landmark_verts"}, idxPath);
    const int nv = rig.numVertices();
    for (const auto& v : j["idx_to_landmark_verts"]) {
        const int i = v.get<int>();
        if (i < 0 || i >= nv) throw InvalidInputError(fileMessage(idxPath, "landmark vertex " + std::to_string(i) + " out of range"));
        rig.landmarkVertices.push_back(i);
    }
    if (rig.landmarkVertices.size() != 68)
        throw InvalidInputError(fileMessage(idxPath, "expected 68 landmarks, found " + std::to_string(rig.landmarkVertices.size())));
    if (j.contains("idx_to_rigid_verts"))
        for (const auto& v : j["idx_to_rigid_verts"]) {
            const int i = v.get<int>();
            if (i >= 0 && i < nv) rig.rigidVertices.push_back(i);
        }
    std::sort(rig.rigidVertices.begin(), rig.rigidVertices.end());
    updateNormals(rig.neutral);
    rig.validate(dir);
    return rig;
}

std::vector<Eigen::MatrixX3d> loadIctIdentityModes(const std::string& dir, int maxModes) {
    const FaceMesh neutral = readMesh(dir + "/generic_neutral_mesh.obj", "cm");
    std::vector<Eigen::MatrixX3d> modes;
    for (int k = 0; k < maxModes; ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "/identity%03d.obj", k);
        const std::string path = dir + name;
        if (!detail::pathExists(path)) break;
        const FaceMesh m = readMesh(path, "cm");
        if (m.numVertices() != neutral.numVertices())
            throw InvalidInputError(fileMessage(path, "vertex count differs from the neutral"));
        modes.push_back(m.vertices - neutral.vertices);
    }
    return modes;
}

FaceModel loadIctFaceModel(const std::string& dir, const IctRigOptions& options) {
    FaceModel m;
    m.name = dir;
    m.rig = loadIctRig(dir, options);
    m.identityModes = loadIctIdentityModes(dir, 1000);
    for (int k = 0; k < m.numIdentityModes(); ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "identity%03d", k);
        m.identityNames.push_back(name);
    }
    m.validate(dir);
    return m;
}

Rig mixIdentity(const Rig& rig, const std::string& dir, const Eigen::VectorXd& coefficients) {
    const auto modes = loadIctIdentityModes(dir, static_cast<int>(coefficients.size()));
    if (static_cast<Eigen::Index>(modes.size()) < coefficients.size())
        throw InvalidInputError(fileMessage(dir, std::to_string(coefficients.size()) + " identity coefficients for " +
                                                     std::to_string(modes.size()) + " identity modes"));
    Rig out = rig;
    for (Eigen::Index k = 0; k < coefficients.size(); ++k) {
        if (modes[k].rows() != rig.numVertices())
            throw InvalidInputError(fileMessage(dir, "identity mode vertex count differs from the rig"));
        out.neutral.vertices += coefficients[k] * modes[k];
    }
    updateNormals(out.neutral);
    return out;
}

}  // namespace wrinkle
