/// \file capture/oni_recorder.hpp
/// Recording an OpenNI2 device (a sensor, or OpenNI2's test device "Dummy") into
/// an .oni file that oni:FILE (and any OpenNI2 program) plays back: depth
/// (lossless) and colour (uncompressed), registered depth->colour where the
/// device supports it. The file is written under a temporary name and renamed
/// only once it is complete, so an interrupted or failed recording never leaves
/// a half-written FILE.oni.
#pragma once

#include <functional>
#include <string>

#include "wrinkle/capture/frame.hpp"

namespace wrinkle {

/// Options of recordOni.
struct OniRecordOptions {
    std::string uri;           ///< "" = first device, else a URI such as "Dummy"
    bool color = true;         ///< record the colour stream too (when the device has one)
    long long maxFrames = -1;  ///< stop after this many depth frames (-1 = no limit)
    double maxSeconds = -1;    ///< stop after this long (-1 = no limit)
    int lostAfterMilliseconds = 5000;  ///< no depth frame for this long: the device is gone, the recording ends
    /// Polled between frames: true ends the recording (e.g. Ctrl-C); the file is still finished.
    std::function<bool()> stopRequested;
    /// Called for every depth frame read while recording (progress, checks): the
    /// frame as the live source would deliver it (depth in metres, colour when paired).
    std::function<void(const Frame&)> onFrame;
};

/// What recordOni wrote, read back from the finished file.
struct OniRecordResult {
    std::string file;
    long long depthFrames = 0, colorFrames = 0;  ///< frames in the file
    long long framesSeen = 0;                    ///< depth frames onFrame saw
    double seconds = 0;                          ///< wall time of the recording
    int depthWidth = 0, depthHeight = 0, colorWidth = 0, colorHeight = 0;
    bool registered = false;                     ///< depth registered to colour by the device
    std::string stoppedBy;                       ///< "frames", "seconds", "stop request" or the reason the device ended
    std::string uri;                             ///< the device recorded

    /// "recorded 60 depth + 60 colour frames (320x240 depth, 320x240 colour) in 2.0 s from Dummy to F.oni (stopped by frames)"
    std::string summary() const;
};

/// Records until maxFrames / maxSeconds / stopRequested / the device ends, then
/// finishes the file: writes FILE under a temporary name in the same folder, adds
/// what OpenNI2's player needs to play it (capture/oni_file.hpp addOniCropping),
/// checks it with inspectOniFile and renames it onto `file`. Throws IoError
/// naming the file or device when it cannot (no device, unwritable folder, no
/// frame recorded), InvalidInputError when the build has no OpenNI2.
OniRecordResult recordOni(const std::string& file, const OniRecordOptions& options);

}  // namespace wrinkle
