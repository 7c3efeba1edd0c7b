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
void addWrinklesCommand(CLI::App& app, int& exitCode);  // cmd_wrinkles.cpp: UV wrinkle height field + ground truth
void addPatchCommand(CLI::App& app, int& exitCode);     // cmd_patch.cpp: flat skin patch (height, gradient, photo)
void addCaptureCommand(CLI::App& app, int& exitCode);   // cmd_capture.cpp: one RGB-D frame, TUM sequences, scan sets
void addPreviewCommand(CLI::App& app, int& exitCode);   // cmd_preview.cpp: preview PNG of any mesh file
void addExemplarsCommand(CLI::App& app, int& exitCode); // cmd_exemplars.cpp: the built-in exemplar set
void addCompareCommand(CLI::App& app, int& exitCode);   // cmd_compare.cpp: score outputs against ground truth
}  // namespace wrinkle::cli
