// wrinkle-synth: synthesize wrinkle geometry from a face photo (paper section 3).
#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/config.hpp"

int main(int argc, char** argv) {
    return wrinkle::cli::runTool("wrinkle-synth", [&] {
        CLI::App app{"wrinkle-synth: synthesize wrinkle geometry from a face photo (Li et al. 2014, section 3)"};
        app.set_version_flag("--version", WRINKLE_VERSION_STRING);
        app.require_subcommand(1);
        int exitCode = 0;
        wrinkle::cli::addDetectCommand(app, exitCode);
        wrinkle::cli::addSynthCommand(app, exitCode);
        wrinkle::cli::addRunCommand(app, exitCode);
        wrinkle::cli::parse(app, argc, argv);
        return exitCode;
    });
}
