// CLI plumbing shared by the tools: error -> exit code mapping, a terminal
// progress bar, and flag helpers. No algorithms here.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "wrinkle/face_mesh.hpp"
#include "wrinkle/progress.hpp"

namespace wrinkle::cli {

/// Runs `body` (parse + work) and maps libwrinkle errors to documented exit
/// codes (wrinkle::ExitCode), printing "tool: error: message" on stderr.
int runTool(const std::string& tool, const std::function<int()>& body);

/// Parses the command line. --help and --version print and end the tool with
/// exit code 0; a flag error prints CLI11's message and ends it with kExitBadInput.
/// (Both through an exception that runTool turns into the exit code.)
void parse(CLI::App& app, int argc, char** argv);

/// A progress callback that draws a one-line bar on stderr when both stdout and
/// stderr are terminals, and does nothing otherwise (quiet in scripts and logs).
ProgressCallback terminalProgress();

/// readMesh(path, units), then one "tool: note: PATH: 2 non-manifold edges, ..."
/// line on stderr when the mesh has topology defects (they are processed as is;
/// see geometry/mesh_adjacency.hpp MeshTopology).
FaceMesh readMeshNoted(const std::string& tool, const std::string& path, const std::string& units = "unknown");

/// True when stdout is a terminal.
bool stdoutIsTerminal();

/// Parses "a,b,c" numbers (e.g. --rotations 0,30,60); throws InvalidInputError naming the flag.
std::vector<double> parseNumberList(const std::string& text, const std::string& flag);

/// Installs SIGINT/SIGTERM handlers that set a flag instead of killing the
/// process, so batch loops can stop between items; interrupted() reads it.
/// A second signal ends the process at once (exit 130; a staging folder it leaves
/// is removed by the next save into that folder).
void installInterruptHandler();
bool interrupted();

/// Throws CancelledError ("interrupted") when the flag is set; runTool maps it to 130.
void throwIfInterrupted();

/// `inner` (may be empty) plus an interrupt check: the returned callback throws
/// CancelledError once the flag is set, so a long stage stops at its next report.
ProgressCallback interruptibleProgress(ProgressCallback inner);

}  // namespace wrinkle::cli
