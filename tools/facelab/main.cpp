// facelab: write the face lab's test cases (built-in face, ICT rigs, wrinkle
// fields, skin patches, RGB-D captures, TUM sequences, scan sets) to disk, each
// with a preview PNG, for people to inspect.
#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/config.hpp"

int main(int argc, char** argv) {
    return wrinkle::cli::runTool("facelab", [&] {
        CLI::App app{"facelab: synthetic faces, wrinkles and RGB-D captures with exact ground truth"};
        app.set_version_flag("--version", WRINKLE_VERSION_STRING);
        app.require_subcommand(1);
        int exitCode = 0;
        wrinkle::cli::addFaceCommand(app, exitCode);
        wrinkle::cli::addWrinklesCommand(app, exitCode);
        wrinkle::cli::addPatchCommand(app, exitCode);
        wrinkle::cli::addCaptureCommand(app, exitCode);
        wrinkle::cli::addPreviewCommand(app, exitCode);
        wrinkle::cli::addExemplarsCommand(app, exitCode);
        wrinkle::cli::addCompareCommand(app, exitCode);
        wrinkle::cli::parse(app, argc, argv);
        return exitCode;
    });
}
