// Subcommands of facelab, one file each (cmd_<name>.cpp), plus shared rig
// loading. Each adds its CLI11 subcommand to `app` and sets `exitCode`.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "wrinkle/rig.hpp"

namespace wrinkle::cli {

/// "builtin" (default face, mm) or "ict" (../shared/data/ict-facekit or $WRINKLE_DATA_DIR)
/// or a folder path holding an ICT-FaceKit layout.
Rig loadRigSpec(const std::string& spec);

void addFaceCommand(CLI::App& app, int& exitCode);      // cmd_face.cpp: write a rig (OBJs + manifest) + preview
}  // namespace wrinkle::cli
