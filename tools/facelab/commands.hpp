// Subcommands of facelab, one file each (cmd_<name>.cpp). Each adds its CLI11
// subcommand to `app` and sets `exitCode`.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "wrinkle/blendshape/rig_template.hpp"  // loadRigSpec: the rigs --rig names
#include "wrinkle/rig.hpp"

namespace wrinkle::cli {

void addFaceCommand(CLI::App& app, int& exitCode);      // cmd_face.cpp: write a rig (OBJs + manifest) + preview
void addWrinklesCommand(CLI::App& app, int& exitCode);  // cmd_wrinkles.cpp: UV wrinkle height field + ground truth
void addPatchCommand(CLI::App& app, int& exitCode);     // cmd_patch.cpp: flat skin patch (height, gradient, photo)
void addCaptureCommand(CLI::App& app, int& exitCode);   // cmd_capture.cpp: one RGB-D frame, TUM sequences, scan sets
void addPreviewCommand(CLI::App& app, int& exitCode);   // cmd_preview.cpp: preview PNG of any mesh file
void addExemplarsCommand(CLI::App& app, int& exitCode); // cmd_exemplars.cpp: the built-in exemplar set
void addCompareCommand(CLI::App& app, int& exitCode);   // cmd_compare.cpp: score outputs against ground truth
}  // namespace wrinkle::cli
