/// \file io/json_io.hpp
/// JSON manifests for multi-file results (exemplar sets, rigs, regions).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace wrinkle {

/// Parses a JSON file. Throws IoError (missing/unreadable) or InvalidInputError
/// (syntax error, with line) naming the file.
nlohmann::json readJson(const std::string& path);

/// Writes pretty JSON atomically.
void writeJson(const std::string& path, const nlohmann::json& value);

/// Checks that `object` has each key in `keys`; throws InvalidInputError
/// "what: missing key 'k'" otherwise.
void requireKeys(const nlohmann::json& object, const std::vector<std::string>& keys, const std::string& what);

/// Provenance block for manifests: library version, tool, time (UTC ISO 8601).
nlohmann::json provenance(const std::string& tool);

}  // namespace wrinkle
