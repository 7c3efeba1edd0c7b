/// \file model/face_model_io.hpp
/// The compact binary face model (`.wfm`) that the repository ships under data/
/// (data/ict_face.wfm, made by scripts/make-default-data.sh from ../shared): the
/// ICT-FaceKit face area with its neutral, expression and identity deltas, UVs,
/// triangles and landmark vertices, about 4 MB instead of 55 MB of OBJs.
///
/// Layout (little-endian): a 72-byte header {magic "WRKLFWFM", u32 version (1),
/// u32 vertices, triangles, uvs, expressions, identity modes, landmark vertices,
/// rigid vertices, name bytes, char units[8], u64 payload bytes, u64 FNV-1a 64
/// checksum of the payload, u32 detector landmark vertices (0 or 68)}, then the payload:
/// neutral (f32 x 3V), UVs (f32 x 2UV), triangles and UV triangles (u32 x 3F each),
/// landmark, rigid and detector landmark vertices (u32),
/// per shape (expressions, then identity modes) one f32 scale and 3V int16 deltas
/// (delta = scale * q / 32767, so each coordinate is within scale / 65534 of the
/// original), then the shape names, '\n'-separated. The file must end with the payload.
#pragma once

#include <string>

#include "wrinkle/model/face_model.hpp"

namespace wrinkle {

/// Writes `model` (atomically: temporary name, then rename). Throws IoError naming
/// the file when it cannot be written, InvalidInputError for an invalid model.
void writeFaceModel(const std::string& path, const FaceModel& model);

/// Reads a `.wfm` file. Throws IoError (missing or unreadable file) or
/// InvalidInputError naming the file and the problem: wrong magic or version,
/// truncated or with trailing bytes (the size must equal header + payload),
/// checksum mismatch (altered bytes), counts out of range, indices out of range.
FaceModel readFaceModel(const std::string& path);

/// The same from bytes in memory (`what` names them in errors; fuzz target).
FaceModel parseFaceModel(const std::string& bytes, const std::string& what);

}  // namespace wrinkle
