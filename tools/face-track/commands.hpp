// Subcommands of face-track kept in their own files (cmd_<name>.cpp). Each adds
// its CLI11 subcommand to `app` and sets `exitCode` from its callback.
#pragma once

#include <CLI/CLI.hpp>

namespace wrinkle::cli {

void addBuildRigCommand(CLI::App& app, int& exitCode);  // cmd_build_rig.cpp: personalized rig from captures (paper 4)
void addRecordCommand(CLI::App& app, int& exitCode);    // cmd_record.cpp: an OpenNI2 device into an .oni file

}  // namespace wrinkle::cli
