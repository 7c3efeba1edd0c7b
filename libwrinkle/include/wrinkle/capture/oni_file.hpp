/// \file capture/oni_file.hpp
/// Reading the record structure of an OpenNI2 .oni recording without OpenNI2:
/// a check that a file is a complete recording (clear errors for a non-.oni,
/// truncated or unfinished file), its streams and frame counts, and the repair
/// that makes OpenNI2's own player deliver the frames of devices that report no
/// cropping property (the Dummy device, some third-party drivers).
///
/// Layout (OpenNI2 2.2 recorder): a 24-byte file header "NI10", then records,
/// each a 28-byte header (magic "NIR\0", type, node id, fields size including the
/// header, payload size, undo position), fields and payload; an END record
/// closes a finished recording.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace wrinkle {

/// One stream (node) of a recording.
struct OniStreamInfo {
    uint32_t nodeId = 0;
    std::string kind;            ///< "depth", "color", "ir" or "other"
    std::string codec;           ///< four characters: "16zT", "NONE", "JPEG", ...
    long long frames = 0;        ///< data records of this stream in the file
    bool hasCropping = false;    ///< an "xnCropping" property is recorded
};

/// What inspectOniFile found.
struct OniFileInfo {
    std::vector<OniStreamInfo> streams;
    unsigned long long bytes = 0;
    /// Frames of the first stream of `kind` ("depth", "color"), 0 when there is none.
    long long frames(const std::string& kind) const;
    /// True when a stream lacks the cropping property (OpenNI2's player then drops all its frames).
    bool needsCroppingRepair() const;
};

/// Reads the record headers of `path`. Throws IoError naming the file when it
/// cannot be opened, is not an .oni recording, is truncated (a record runs past
/// the end: the byte offset and file size are given) or unfinished (no END
/// record: the recorder did not close it), or has no depth stream.
OniFileInfo inspectOniFile(const std::string& path);

/// Copies `in` to `out` with an "xnCropping" property (cropping off) added after
/// the node record of every stream that has none, fixing every file position the
/// insertion moves (undo positions, the seek tables and their references).
/// Returns the number of properties added (0: `out` is a plain copy). Throws
/// IoError naming the file on a read or write failure; `out` may then be partial,
/// so callers write to a temporary name (io/atomic_file.hpp).
int addOniCropping(const std::string& in, const std::string& out);

}  // namespace wrinkle
