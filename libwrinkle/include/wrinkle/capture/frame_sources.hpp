/// \file capture/frame_sources.hpp
/// Concrete frame sources (TUM RGB-D folders, numbered image sequences, OpenNI2)
/// and the `openSource("scheme:arg")` factory used by the CLIs.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "wrinkle/capture/frame.hpp"

namespace wrinkle {

/// Options of the TUM RGB-D folder reader (rgb.txt, depth.txt, rgb/, depth/).
struct TumOptions {
    double maxTimeDifference = 0.02;  ///< s; rgb/depth pairs further apart are unmatched (TUM associate.py default)
    double depthPerMetre = 5000.0;    ///< 16-bit depth units per metre (TUM: 5000)
    bool requireRgb = false;          ///< true: depth entries without an rgb match are returned as kDropped
    /// Intrinsics; when unset, DIR/intrinsics.json ({"fx",...}) is read if present, else Kinect defaults.
    std::optional<Intrinsics> intrinsics;
};

/// Reads a TUM RGB-D benchmark folder. Depth entries drive the stream; each is
/// paired with the nearest rgb entry within maxTimeDifference (one-to-one,
/// closest pairs first). Missing or undecodable files become kDropped/kCorrupt
/// frames. Throws IoError when depth.txt is missing or unreadable.
std::unique_ptr<FrameSource> openTumFolder(const std::string& dir, const TumOptions& options = {});

/// Options of the numbered image-sequence reader.
struct ImageSequenceOptions {
    std::string rgbPattern = "rgb/%06d.png";      ///< printf pattern relative to the folder ("" = no rgb)
    std::string depthPattern = "depth/%06d.png";  ///< 16-bit PNG
    double depthPerMetre = 1000.0;                ///< 16-bit units per metre (1000 = millimetres)
    int firstIndex = 0;
    double fps = 30.0;                            ///< timestamps = (index - firstIndex) / fps
    std::optional<Intrinsics> intrinsics;         ///< else DIR/intrinsics.json, else Kinect defaults
};

/// Reads DIR/depth/000000.png, ... until the first index with neither file.
/// A missing depth file between existing ones is a kDropped frame.
std::unique_ptr<FrameSource> openImageSequence(const std::string& dir, const ImageSequenceOptions& options = {});

/// Options of the OpenNI2 source.
struct OpenNI2Options {
    std::string uri;             ///< "" = first device; else a device URI ("Dummy", a sensor's URI) or an .oni file
    bool color = true;           ///< open the colour stream too (registered depth->colour when supported)
    /// Live: no depth frame for this long gives a kDropped frame. Playback: the player
    /// delivering nothing for this long ends the stream (stats().endReason).
    int waitMilliseconds = 2000;
    /// Live: no depth frame for this long (or the device reported as disconnected)
    /// ends the stream, with stats().endReason saying why.
    int lostAfterMilliseconds = 5000;
    /// Playback: deliver each frame no earlier than its recorded time after the
    /// first (a slower reader falls behind, no frame is skipped); false = as fast
    /// as the reader reads. Every recorded depth frame is delivered either way.
    bool realtime = false;
};

/// True when this build has the OpenNI2 backend (WRINKLE_HAVE_OPENNI2).
bool openni2Available();

/// Opens a live OpenNI2 device or an .oni recording (played once, no repeat).
/// Live: depth (and colour, best effort: a colour stream that is missing, fails to
/// start, has another aspect ratio or an unsupported format leaves depth-only
/// frames and a note), intrinsics from the device's field of view (Kinect-like
/// defaults with a note when it reports none), registration depth->colour and
/// depth/colour sync where supported. Playback: every depth frame in file order
/// with its recorded timestamp, paired with the nearest colour frame within 20 ms.
/// One source per file at a time: OpenNI2 shares one player between opens of the
/// same file name.
/// Throws IoError "openni2: no device found ..." when no sensor is connected,
/// IoError naming the file for a non-.oni, truncated or unfinished recording
/// (capture/oni_file.hpp), and InvalidInputError when the build has no OpenNI2.
std::unique_ptr<FrameSource> openOpenNI2(const OpenNI2Options& options = {});

/// Options openSource passes to the sources that use them.
struct SourceOptions {
    bool realtime = false;  ///< oni:FILE playback paced at the recorded rate (OpenNI2Options::realtime)
};

/// Opens "tum:DIR", "images:DIR", "oni:FILE", "openni2" or "openni2:URI", or a
/// scheme registered with registerSourceScheme (e.g. the face lab's "facelab:...").
/// A bare existing folder with depth.txt is read as TUM. Throws InvalidInputError
/// for an unknown scheme.
std::unique_ptr<FrameSource> openSource(const std::string& spec, const SourceOptions& options = {});

/// Adds a scheme to openSource (e.g. registerSourceScheme("facelab", fn)); the
/// function receives the text after "scheme:". Replaces an earlier registration.
void registerSourceScheme(const std::string& scheme,
                          std::function<std::unique_ptr<FrameSource>(const std::string& arg)> factory);

}  // namespace wrinkle
