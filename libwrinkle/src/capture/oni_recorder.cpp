// OniRecordResult::summary, and recordOni in builds without OpenNI2
// (the recorder itself is openni2_recorder.cpp).
#include "wrinkle/capture/oni_recorder.hpp"

#include <cstdio>

#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

std::string OniRecordResult::summary() const {
    char buf[512];
    std::snprintf(buf, sizeof buf, "recorded %lld depth + %lld colour frames (%dx%d depth, %s) in %.1f s from %s to %s (stopped by %s)",
                  depthFrames, colorFrames, depthWidth, depthHeight,
                  colorFrames > 0 ? (std::to_string(colorWidth) + "x" + std::to_string(colorHeight) + " colour").c_str()
                                  : "no colour",
                  seconds, uri.c_str(), file.c_str(), stoppedBy.c_str());
    return buf;
}

#if !WRINKLE_HAVE_OPENNI2
OniRecordResult recordOni(const std::string&, const OniRecordOptions&) {
    throw InvalidInputError("record: this build of libwrinkle has no OpenNI2 backend "
                            "(install libopenni2-dev and reconfigure with -DWRINKLE_WITH_OPENNI2=ON)");
}
#endif

}  // namespace wrinkle
