#include "cli_common.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"
#include "wrinkle/io/mesh_io.hpp"

namespace wrinkle::cli {

namespace {
struct ExitRequest {
    int code;
};
}  // namespace

void parse(CLI::App& app, int argc, char** argv) {
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);  // prints help, version or the error
        throw ExitRequest{code == 0 ? 0 : static_cast<int>(kExitBadInput)};
    }
}

int runTool(const std::string& tool, const std::function<int()>& body) {
    try {
        return body();
    } catch (const ExitRequest& r) {
        return r.code;
    } catch (const CLI::ParseError& e) {
        // --help and --version are ParseErrors with exit code 0.
        if (e.get_exit_code() == 0) return 0;
        std::cerr << tool << ": error: " << e.what() << "\n(run '" << tool << " --help' for usage)\n";
        return kExitBadInput;
    } catch (const InvalidInputError& e) {
        std::cerr << tool << ": error: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const IoError& e) {
        std::cerr << tool << ": error: " << e.what() << "\n";
        return kExitIo;
    } catch (const SolverError& e) {
        std::cerr << tool << ": error: " << e.what() << "\n";
        return kExitSolver;
    } catch (const CancelledError& e) {
        std::cerr << tool << ": " << e.what() << "\n";
        return kExitInterrupted;
    } catch (const std::exception& e) {
        std::cerr << tool << ": error: " << e.what() << "\n";
        return kExitFailure;
    }
}

bool stdoutIsTerminal() { return ::isatty(STDOUT_FILENO) == 1; }

ProgressCallback terminalProgress() {
    if (!stdoutIsTerminal() || ::isatty(STDERR_FILENO) != 1) return {};
    return [](const std::string& stage, double fraction) {
        const int width = 30;
        const int filled = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * width + 0.5);
        std::string bar(filled, '#');
        bar.resize(width, '.');
        std::fprintf(stderr, "\r%-24.24s [%s] %3d%%", stage.c_str(), bar.c_str(),
                     static_cast<int>(fraction * 100 + 0.5));
        if (fraction >= 1.0) std::fprintf(stderr, "\n");
        std::fflush(stderr);
    };
}

std::vector<double> parseNumberList(const std::string& text, const std::string& flag) {
    std::vector<double> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        try {
            size_t used = 0;
            out.push_back(std::stod(item, &used));
            if (used != item.size()) throw std::invalid_argument(item);
        } catch (const std::exception&) {
            throw InvalidInputError(flag + ": '" + item + "' is not a number");
        }
    }
    if (out.empty()) throw InvalidInputError(flag + ": expected a comma-separated list of numbers");
    return out;
}

namespace {
std::atomic<bool> gInterrupted{false};
extern "C" void onSignal(int) {
    if (gInterrupted.exchange(true)) ::_exit(kExitInterrupted);  // second signal: stop now
}
}  // namespace

void installInterruptHandler() {
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;  // reads and writes in progress are not cut short
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}
bool interrupted() { return gInterrupted.load(); }

void throwIfInterrupted() {
    if (interrupted()) throw CancelledError("interrupted");
}

ProgressCallback interruptibleProgress(ProgressCallback inner) {
    return [inner = std::move(inner)](const std::string& stage, double fraction) {
        throwIfInterrupted();
        if (inner) inner(stage, fraction);
    };
}

FaceMesh readMeshNoted(const std::string& tool, const std::string& path, const std::string& units) {
    FaceMesh m = readMesh(path, units);
    const MeshTopology t = meshTopology(m.triangles, m.numVertices());
    if (!t.manifold()) std::cerr << tool << ": note: " << path << ": " << t.report() << " (processed as is)\n";
    return m;
}

}  // namespace wrinkle::cli
