/// \file model/default_data.hpp
/// Where the repository's realistic defaults live (data/: the ICT-FaceKit face model
/// `ict_face.wfm` and the Lee Perry-Smith exemplar set `exemplars_lps/`), so that a
/// fresh clone and an installed libwrinkle run on a real face without ../shared.
///
/// Search order: $WRINKLE_DEFAULTS_DIR (when set it must hold the files), the source
/// tree's data/ compiled in at build time, the installed share/wrinkle/ (also compiled
/// in: CMAKE_INSTALL_PREFIX/share/wrinkle), then share/wrinkle relative to the running
/// program's folder (../share/wrinkle beside bin/, for a moved install).
#pragma once

#include <string>
#include <vector>

#include "wrinkle/model/face_model.hpp"

namespace wrinkle {

/// File name of the default face model inside the data folder.
inline constexpr const char* kDefaultFaceModelFile = "ict_face.wfm";
/// Folder name of the default exemplar set inside the data folder.
inline constexpr const char* kDefaultExemplarsDir = "exemplars_lps";

/// The folders searched, in order (for messages and --help).
std::vector<std::string> defaultDataSearchPath();

/// The first folder of defaultDataSearchPath() that holds `entry` (a file or folder
/// name, e.g. kDefaultFaceModelFile); its full path. Throws IoError naming every folder
/// tried when none has it (or when $WRINKLE_DEFAULTS_DIR is set and lacks it).
std::string findDefaultData(const std::string& entry);

/// readFaceModel(findDefaultData(kDefaultFaceModelFile)): the ICT-FaceKit face area
/// (centimetres, 55 expressions, 10 identity modes, 68 landmark vertices).
FaceModel loadDefaultFaceModel();

}  // namespace wrinkle
