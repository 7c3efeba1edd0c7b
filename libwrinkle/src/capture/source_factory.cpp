// openSource("scheme:arg") and the scheme registry.
#include <filesystem>
#include <map>
#include <mutex>

#include "detail/fs_query.hpp"
#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {
namespace {

using Factory = std::function<std::unique_ptr<FrameSource>(const std::string&)>;

std::mutex& registryMutex() {
    static std::mutex m;
    return m;
}
std::map<std::string, Factory>& registry() {
    static std::map<std::string, Factory> r;
    return r;
}

}  // namespace

void registerSourceScheme(const std::string& scheme, Factory factory) {
    std::lock_guard<std::mutex> lock(registryMutex());
    registry()[scheme] = std::move(factory);
}

std::unique_ptr<FrameSource> openSource(const std::string& spec, const SourceOptions& options) {
    if (spec.empty()) throw InvalidInputError("source: empty specification (use tum:DIR, images:DIR, oni:FILE or openni2)");
    const auto colon = spec.find(':');
    std::string scheme = colon == std::string::npos ? spec : spec.substr(0, colon);
    const std::string arg = colon == std::string::npos ? std::string() : spec.substr(colon + 1);
    if (colon == std::string::npos && detail::pathExists(std::filesystem::path(spec) / "depth.txt"))
        return openTumFolder(spec);
    if (scheme == "tum") return openTumFolder(arg);
    if (scheme == "images") return openImageSequence(arg);
    if (scheme == "oni") {
        if (arg.empty()) throw InvalidInputError("source oni: needs a file, e.g. oni:capture.oni");
        if (!detail::pathExists(arg)) throw IoError(fileMessage(arg, "no such .oni file"));
        if (detail::isDirectory(arg)) throw IoError(fileMessage(arg, "is a folder, not an .oni recording"));
        OpenNI2Options o;
        o.uri = arg;
        o.realtime = options.realtime;
        return openOpenNI2(o);
    }
    if (scheme == "openni2") {
        OpenNI2Options o;
        o.uri = arg;
        o.realtime = options.realtime;
        return openOpenNI2(o);
    }
    Factory f;
    {
        std::lock_guard<std::mutex> lock(registryMutex());
        auto it = registry().find(scheme);
        if (it != registry().end()) f = it->second;
    }
    if (f) return f(arg);
    throw InvalidInputError("source '" + spec + "': unknown scheme '" + scheme +
                            "' (known: tum:DIR, images:DIR, oni:FILE, openni2[:URI] and registered ones)");
}

#if !WRINKLE_HAVE_OPENNI2
bool openni2Available() { return false; }
std::unique_ptr<FrameSource> openOpenNI2(const OpenNI2Options&) {
    throw InvalidInputError("openni2: this build of libwrinkle has no OpenNI2 backend "
                            "(install libopenni2-dev and reconfigure with -DWRINKLE_WITH_OPENNI2=ON)");
}
#endif

}  // namespace wrinkle
