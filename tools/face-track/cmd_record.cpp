// face-track record: an OpenNI2 device (a sensor, or OpenNI2's test device
// "Dummy") into an .oni file that `face-track run --source oni:FILE` tracks later
// (capture/oni_recorder.hpp). Ctrl-C ends the recording and keeps a valid file.
//   face-track record --source openni2[:URI] --out FILE.oni [--frames N] [--seconds S] [--no-color]
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/capture/oni_recorder.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle::cli {

void addRecordCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("record", "record an OpenNI2 device (depth + colour) into an .oni file for `run --source oni:FILE`");
    struct Args {
        std::string source, out;
        long long frames = -1;
        double seconds = -1;
        bool color = true;
    };
    auto a = std::make_shared<Args>();
    cmd->add_option("--source", a->source, "openni2 (first device) or openni2:URI (e.g. openni2:Dummy, OpenNI2's test device)")
        ->required();
    cmd->add_option("--out", a->out, "the .oni file to write (written under a temporary name, renamed when complete)")
        ->required();
    cmd->add_option("--frames", a->frames, "stop after this many depth frames (-1 = until --seconds or Ctrl-C)");
    cmd->add_option("--seconds", a->seconds, "stop after this many seconds (-1 = until --frames or Ctrl-C)");
    cmd->add_flag("!--no-color", a->color, "record depth only");
    cmd->callback([a, &exitCode] {
        const std::string& s = a->source;
        if (s != "openni2" && s.rfind("openni2:", 0) != 0)
            throw InvalidInputError("record: --source must be openni2 or openni2:URI (got '" + s + "')");
        if (a->out.size() < 5 || a->out.substr(a->out.size() - 4) != ".oni")
            throw InvalidInputError("record: --out must name an .oni file (got '" + a->out + "')");
        if (a->frames == 0 || a->frames < -1) throw InvalidInputError("record: --frames must be > 0 (or -1)");
        if (!(a->seconds > 0) && a->seconds != -1) throw InvalidInputError("record: --seconds must be > 0 (or -1)");
        OniRecordOptions o;
        o.uri = s.size() > 8 ? s.substr(8) : std::string();
        o.color = a->color;
        o.maxFrames = a->frames;
        o.maxSeconds = a->seconds;
        installInterruptHandler();
        o.stopRequested = [] { return interrupted(); };
        const bool tty = stdoutIsTerminal();
        const auto t0 = std::chrono::steady_clock::now();
        o.onFrame = [&](const Frame& f) {
            if (!tty) return;
            const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::fprintf(stderr, "\rrecording: frame %lld  %.1f s  %.1f fps  %s   ", f.index + 1, t,
                         (f.index + 1) / std::max(1e-9, t), f.rgb.empty() ? "depth only" : "depth + colour");
        };
        std::cout << "face-track: recording " << s << " to " << a->out << " (Ctrl-C stops and keeps the file)" << std::endl;
        const OniRecordResult r = recordOni(a->out, o);
        if (tty) std::fprintf(stderr, "\n");
        std::cout << "face-track: " << r.summary() << std::endl;
        if (r.stoppedBy != "frames" && r.stoppedBy != "seconds" && r.stoppedBy != "stop request")
            throw IoError("record: " + r.uri + ": " + r.stoppedBy + " (the frames before it are in " + a->out + ")");
        exitCode = interrupted() ? kExitInterrupted : kExitOk;
    });
}

}  // namespace wrinkle::cli
