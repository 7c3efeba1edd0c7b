/// \file facelab/ict_rig.hpp
/// Forwarding header: the face models moved to the model module (wrinkle/model/ict_rig.hpp).
#pragma once

#include "wrinkle/model/ict_rig.hpp"
