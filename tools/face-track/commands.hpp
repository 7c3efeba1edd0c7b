// Subcommands of face-track kept in their own files (cmd_<name>.cpp). Each adds
// its CLI11 subcommand to `app` and sets `exitCode` from its callback.
#pragma once

#include <CLI/CLI.hpp>

namespace wrinkle::cli {

void addBuildRigCommand(CLI::App& app, int& exitCode);  // cmd_build_rig.cpp: personalized rig from captures (paper 4)

}  // namespace wrinkle::cli
