/// \file facelab/builtin_face.hpp
/// Forwarding header: the face models moved to the model module (wrinkle/model/builtin_face.hpp).
#pragma once

#include "wrinkle/model/builtin_face.hpp"
