// Templates for rig building and the paper's expression list.
#include "detail/fs_query.hpp"
#include "wrinkle/blendshape/rig_template.hpp"

#include <cstdlib>
#include <filesystem>

#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/model/builtin_face.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/model/face_model_io.hpp"
#include "wrinkle/model/ict_rig.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle {

namespace fs = std::filesystem;

namespace {

// Where "ict" / "ict:DIR" points: the folder given, else $WRINKLE_DATA_DIR/ict-facekit or
// ../shared/data/ict-facekit, else (no such folder) the repository's data/ict_face.wfm.
std::string resolveIct(const std::string& spec) {
    if (spec.size() > 4) return spec.substr(4);  // "ict:DIR"
    const char* env = std::getenv("WRINKLE_DATA_DIR");
    const std::string dir = (env && *env) ? std::string(env) + "/ict-facekit" : "../shared/data/ict-facekit";
    if (detail::pathExists(dir + "/generic_neutral_mesh.obj")) return dir;
    return findDefaultData(kDefaultFaceModelFile);
}

bool endsWith(const std::string& s, const char* tail) {
    const std::string t(tail);
    return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

}  // namespace

Rig loadRigSpec(const std::string& spec) {
    if (spec == "builtin") return builtinFace();
    std::string path = spec;
    if (spec == "ict" || spec.rfind("ict:", 0) == 0) path = resolveIct(spec);
    if (endsWith(path, ".wfm")) return readFaceModel(path).rig;
    if (endsWith(path, ".gltf") || endsWith(path, ".glb")) return importGltfRig(path);
    if (detail::pathExists(path + "/manifest.json") || detail::pathExists(path + "/rig.json")) return readRigFolder(path);
    if (detail::pathExists(path + "/generic_neutral_mesh.obj")) return loadIctRig(path);
    throw IoError(fileMessage(path, "not a rig: expected 'builtin', 'ict[:DIR]', a .wfm face model, an ICT-FaceKit "
                                    "folder, a rig folder (manifest.json) or a .gltf/.glb file"));
}

RigTemplate loadRigTemplate(const std::string& spec) {
    RigTemplate t;
    t.name = spec;
    if (spec == "builtin") {
        t.rig = builtinFace();
        return t;
    }
    std::string dir = spec;
    auto fromModel = [&](const std::string& path) {
        FaceModel m = readFaceModel(path);
        t.rig = std::move(m.rig);
        t.identityModes = std::move(m.identityModes);
        return t;
    };
    if (spec == "ict" || spec.rfind("ict:", 0) == 0) dir = resolveIct(spec);
    if (endsWith(dir, ".wfm")) return fromModel(dir);
    if (detail::pathExists(dir + "/manifest.json") || detail::pathExists(dir + "/rig.json")) {
        t.rig = readRigFolder(dir);
        return t;
    }
    if (!detail::pathExists(dir + "/generic_neutral_mesh.obj"))
        throw IoError(fileMessage(dir, "not a template: expected 'builtin', 'ict', an ICT-FaceKit folder or a rig folder"));
    t.rig = loadIctRig(dir);
    t.identityModes = loadIctIdentityModes(dir, 10);
    const nlohmann::json j = readJson(dir + "/vertex_indices.json");
    if (j.contains("idx_to_fitting_verts"))
        for (const auto& v : j["idx_to_fitting_verts"]) {
            const int i = v.get<int>();
            if (i >= 0 && i < t.rig.numVertices()) t.fitVertices.push_back(i);
        }
    return t;
}

const std::vector<ExpressionRecipe>& paperExpressionRecipes() {
    static const std::vector<ExpressionRecipe> list = {
        {"smile", {{"mouthSmile_L", 1}, {"mouthSmile_R", 1}}},
        {"grin",
         {{"mouthSmile_L", 0.8}, {"mouthSmile_R", 0.8}, {"mouthStretch_L", 0.4}, {"mouthStretch_R", 0.4},
          {"mouthUpperUp_L", 0.5}, {"mouthUpperUp_R", 0.5}, {"mouthLowerDown_L", 0.5}, {"mouthLowerDown_R", 0.5}}},
        {"browLower", {{"browDown_L", 1}, {"browDown_R", 1}}},
        {"browRaiser", {{"browInnerUp_L", 1}, {"browInnerUp_R", 1}, {"browOuterUp_L", 1}, {"browOuterUp_R", 1}}},
        {"mouthOpen", {{"jawOpen", 0.8}}},
        {"jawLeft", {{"jawLeft", 1}}},
        {"jawRight", {{"jawRight", 1}}},
        {"jawForward", {{"jawForward", 1}}},
        {"mouthLeft", {{"mouthLeft", 1}}},
        {"mouthRight", {{"mouthRight", 1}}},
        {"cheekBlow", {{"cheekPuff_L", 1}, {"cheekPuff_R", 1}}},
        {"lipFunnel", {{"mouthFunnel", 1}}},
        {"lipPucker", {{"mouthPucker", 1}}},
        {"chinRaiser", {{"mouthShrugLower", 1}}},
        {"eyeBlinkLeft", {{"eyeBlink_L", 1}}},
        {"eyeBlinkRight", {{"eyeBlink_R", 1}}},
        {"cheekSquint", {{"cheekSquint_L", 1}, {"cheekSquint_R", 1}}},
        {"noseSneer", {{"noseSneer_L", 1}, {"noseSneer_R", 1}}},
        {"mouthFrown", {{"mouthFrown_L", 1}, {"mouthFrown_R", 1}}},
        {"mouthStretch", {{"mouthStretch_L", 1}, {"mouthStretch_R", 1}}},
    };
    return list;
}

bool templateDelta(const Rig& rig, const std::string& name, Eigen::MatrixX3d& delta) {
    if (const int k = rig.find(name); k >= 0) {
        delta = rig.deltas[k];
        return true;
    }
    for (const auto& r : paperExpressionRecipes()) {
        if (r.name != name) continue;
        Eigen::MatrixX3d d = Eigen::MatrixX3d::Zero(rig.numVertices(), 3);
        for (const auto& [shape, w] : r.shapes) {
            const int k = rig.find(shape);
            if (k < 0) return false;
            d += w * rig.deltas[k];
        }
        delta = d;
        return true;
    }
    return false;
}

Rig rigForExpressions(const Rig& rig, const std::vector<std::string>& names) {
    Rig out = rig;
    out.names.clear();
    out.deltas.clear();
    for (const auto& n : names) {
        Eigen::MatrixX3d d;
        if (!templateDelta(rig, n, d)) throw InvalidInputError("rigForExpressions: cannot make expression '" + n + "'");
        out.names.push_back(n);
        out.deltas.push_back(d);
    }
    return out;
}

}  // namespace wrinkle
