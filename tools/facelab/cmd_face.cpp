// facelab face: write a rig (neutral + expressions as OBJ, manifest) and previews.
#include <filesystem>
#include <iostream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/ict_rig.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/render/preview.hpp"

namespace wrinkle::cli {

void addFaceCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("face", "write a rig (neutral + expressions as OBJ, rig.json) and preview PNGs");
    struct Args {
        std::string rig = "builtin", out, expression;
        bool meshes = false;
        double weight = 1.0;
    };
    auto args = std::make_shared<Args>();
    cmd->add_option("--rig", args->rig, "builtin, ict, or an ICT-FaceKit folder")->capture_default_str();
    cmd->add_option("-o,--out", args->out, "output folder")->required();
    cmd->add_option("--expression", args->expression, "expression to show beside the neutral in preview.png");
    cmd->add_option("--weight", args->weight, "weight of --expression")->capture_default_str();
    cmd->add_flag("--meshes", args->meshes, "also write every expression as OBJ");
    cmd->callback([args, &exitCode] {
        const Rig rig = loadRigSpec(args->rig);
        ensureDirectory(args->out);
        writeMesh(args->out + "/neutral.obj", rig.neutral);
        nlohmann::json manifest{{"units", rig.neutral.units},
                                {"vertices", rig.numVertices()},
                                {"triangles", rig.neutral.numTriangles()},
                                {"neutral", "neutral.obj"},
                                {"expressions", rig.names},
                                {"landmarkVertices", rig.landmarkVertices},
                                {"rigidVertices", rig.rigidVertices},
                                {"provenance", provenance("facelab face")}};
        if (args->meshes)
            for (int i = 0; i < rig.numShapes(); ++i) writeMesh(args->out + "/" + rig.names[i] + ".obj", rig.expression(i));
        writeJson(args->out + "/rig.json", manifest);
        PreviewOptions po;
        po.title = "neutral (" + std::to_string(rig.numVertices()) + " vertices)";
        writePreview(args->out + "/preview_neutral.png", rig.neutral, po);
        if (!args->expression.empty()) {
            const int k = rig.find(args->expression);
            if (k < 0) throw InvalidInputError("--expression: no shape named '" + args->expression + "'");
            Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.numShapes());
            w[k] = args->weight;
            FaceMesh e = rig.neutral;
            e.vertices = rig.reconstruct(w);
            e.normals.resize(0, 3);
            po.title = args->expression;
            po.vertexValues = rig.deltas[k].rowwise().norm() * args->weight;
            writePreview(args->out + "/preview_" + args->expression + ".png", e, po);
        }
        std::cout << "facelab face: " << rig.numVertices() << " vertices, " << rig.numShapes() << " expressions, units "
                  << rig.neutral.units << " -> " << args->out << "\n";
        exitCode = 0;
    });
}

}  // namespace wrinkle::cli
