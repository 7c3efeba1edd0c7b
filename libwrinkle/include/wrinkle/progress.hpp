/// \file progress.hpp
/// Progress reporting for long work. Stages call the callback with a short stage
/// name and the fraction done in [0, 1]; CLIs draw it as a bar on a terminal.
#pragma once

#include <functional>
#include <string>

namespace wrinkle {

/// Called from the thread that runs the stage; must be cheap. May be empty.
/// The callback may throw (CancelledError, error.hpp) to stop the stage: the
/// exception leaves the stage with nothing written and no state kept.
using ProgressCallback = std::function<void(const std::string& stage, double fraction)>;

/// Calls `cb` when it is set.
inline void reportProgress(const ProgressCallback& cb, const std::string& stage, double fraction) {
    if (cb) cb(stage, fraction);
}

}  // namespace wrinkle
