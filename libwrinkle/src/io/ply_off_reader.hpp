// Private: strict PLY (ASCII and binary) and OFF readers. OpenMesh's readers
// loop forever or index out of bounds on some corrupt files (found by
// tests/fuzz/fuzz_mesh), so libwrinkle parses these formats itself and uses
// OpenMesh only to write them.
#pragma once

#include <string>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle::detail {

/// Reads positions and faces (fan-triangulated) of a .ply or .off file. Throws
/// IoError (unreadable) or InvalidInputError (malformed, truncated, out-of-range
/// index, over kMaxMeshElements) naming the file.
FaceMesh readPlyOrOff(const std::string& path, bool isPly);

}  // namespace wrinkle::detail
