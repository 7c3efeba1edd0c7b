/// \file io/atomic_file.hpp
/// Write-then-rename: a result file is either complete or absent.
#pragma once

#include <functional>
#include <string>

namespace wrinkle {

/// Calls `write(tmpPath)` with a temporary name in the same folder as `path`
/// (same extension, so format-by-extension writers work), then renames it onto
/// `path`. On any exception the temporary file is removed and the error rethrown;
/// a rename failure throws IoError naming `path`. Creates no folders.
void writeAtomically(const std::string& path, const std::function<void(const std::string& tmpPath)>& write);

/// Creates `dir` and its parents; throws IoError naming it on failure.
void ensureDirectory(const std::string& dir);

/// Checks before long work that files can be created in `dir`: creates it (and
/// its parents) if needed, writes and removes a small probe file, and removes the
/// folders it created again. Throws IoError naming `dir` when it cannot (a parent
/// is a file, read-only or pseudo file system, no space). A full disk can still
/// show later, when the real files are written.
void checkWritableFolder(const std::string& dir);

}  // namespace wrinkle
