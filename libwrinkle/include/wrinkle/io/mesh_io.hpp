/// \file io/mesh_io.hpp
/// Mesh files: OBJ (with per-corner UVs, written and read by libwrinkle itself),
/// PLY and OFF (through OpenMesh). Quads and polygons are fan-triangulated on read.
#pragma once

#include <string>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

/// Largest mesh a reader accepts (vertices or faces); bigger files are refused
/// with InvalidInputError instead of allocating without bound.
constexpr long long kMaxMeshElements = 50'000'000;

/// Reads .obj, .ply or .off by extension. Throws IoError (missing, unreadable,
/// truncated) or InvalidInputError (empty, NaN, out-of-range index), both naming the file.
/// `units` is stored in the mesh (files carry none).
FaceMesh readMesh(const std::string& path, const std::string& units = "unknown");

/// Writes by extension (.obj keeps UVs; .ply/.off keep positions and triangles).
/// Writes to a temporary file and renames, so a failure leaves no partial file.
void writeMesh(const std::string& path, const FaceMesh& mesh);

}  // namespace wrinkle
