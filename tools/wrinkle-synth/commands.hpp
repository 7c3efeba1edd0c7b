// Subcommands of wrinkle-synth, one file each (cmd_<name>.cpp). Each adds its
// CLI11 subcommand to `app` and sets `exitCode` from its callback.
#pragma once

#include <CLI/CLI.hpp>

namespace wrinkle::cli {

void addDetectCommand(CLI::App& app, int& exitCode);  // cmd_detect.cpp: salient wrinkle regions (paper 3.2)
void addSynthCommand(CLI::App& app, int& exitCode);   // cmd_synth.cpp: height from gradients (paper 3.3, Eq. 1)
void addRunCommand(CLI::App& app, int& exitCode);     // cmd_run.cpp: detect -> synthesize -> displace, one photo or a batch

}  // namespace wrinkle::cli
