// facelab preview: front + three-quarter preview PNG of any mesh file.
#include <iostream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/render/preview.hpp"

namespace wrinkle::cli {

void addPreviewCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("preview", "write a shaded preview PNG (front + three-quarter) of a mesh file");
    auto mesh = std::make_shared<std::string>(), out = std::make_shared<std::string>();
    auto o = std::make_shared<PreviewOptions>();
    cmd->add_option("mesh", *mesh, "OBJ, PLY or OFF")->required();
    cmd->add_option("-o,--out", *out, "PNG to write")->required();
    cmd->add_option("--yaw", o->threeQuarterYawDeg, "second view's turn, degrees (0 = front only)")->capture_default_str();
    cmd->add_option("--title", o->title);
    cmd->callback([=, &exitCode] {
        const FaceMesh m = cli::readMeshNoted("facelab preview", *mesh);
        writePreview(*out, m, *o);
        std::cout << "facelab preview: " << m.numVertices() << " vertices -> " << *out << "\n";
        exitCode = 0;
    });
}

}  // namespace wrinkle::cli
