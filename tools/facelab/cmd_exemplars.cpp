// facelab exemplars: the built-in exemplar set (procedural skin patch, six rotations).
#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/facelab/builtin_exemplars.hpp"
#include "wrinkle/io/atomic_file.hpp"

#include <iostream>
#include <memory>

namespace wrinkle::cli {

void addExemplarsCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("exemplars", "write the built-in exemplar set (skin patch as M_e + T_e crop, 6 rotations)");
    auto out = std::make_shared<std::string>();
    auto o = std::make_shared<BuiltinExemplarOptions>();
    cmd->add_option("-o,--out", *out, "output folder (manifest.json + one EXR per exemplar)")->required();
    cmd->add_option("--size", o->patch.size, "exemplar side, pixels")->capture_default_str();
    cmd->add_option("--seed", o->patch.seed)->capture_default_str();
    cmd->add_option("--wrinkles", o->patch.wrinkles, "number of furrows")->capture_default_str();
    cmd->callback([out, o, &exitCode] {
        const ExemplarSet set = builtinExemplarSet(*o);
        ensureDirectory(*out);
        set.save(*out);
        std::cout << "wrote " << set.size() << " exemplars (" << set.exemplars.front().width() << "x"
                  << set.exemplars.front().height() << ", " << set.exemplars.front().mmPerPixel << " mm/px) to " << *out
                  << "\n";
        exitCode = 0;
    });
}

}  // namespace wrinkle::cli
