/// \file error.hpp
/// The library's small error family. Every reader and stage throws one of these
/// with a message that names the file (when there is one) and the problem.
/// Non-convergence of an iterative solver is reported in the stage's Result, not
/// thrown; SolverError is for solvers that cannot run at all.
#pragma once

#include <stdexcept>
#include <string>

namespace wrinkle {

/// Base of all libwrinkle errors.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The input is unusable: wrong size, empty mesh, NaN, out-of-range index, bad option.
class InvalidInputError : public Error {
public:
    using Error::Error;
};

/// A file could not be read or written (missing, truncated, corrupt, unwritable).
class IoError : public Error {
public:
    using Error::Error;
};

/// A numerical solver could not run (singular system, Ceres failure).
class SolverError : public Error {
public:
    using Error::Error;
};

/// A long stage was asked to stop: its ProgressCallback threw this (e.g. on
/// Ctrl-C). The stage leaves no partial results; tools exit with kExitInterrupted.
class CancelledError : public Error {
public:
    using Error::Error;
};

/// Exit codes of the command-line tools (documented in README "Exit codes").
enum ExitCode : int {
    kExitOk = 0,
    kExitFailure = 1,       ///< unexpected failure, or some batch jobs failed
    kExitBadInput = 2,      ///< bad flags or unusable input (InvalidInputError)
    kExitIo = 3,            ///< a file could not be read or written (IoError)
    kExitSolver = 4,        ///< a solver could not run (SolverError)
    kExitInterrupted = 130  ///< stopped by SIGINT/SIGTERM; finished items are kept
};

/// "path: message", the form every file error takes.
inline std::string fileMessage(const std::string& path, const std::string& message) {
    return path + ": " + message;
}

}  // namespace wrinkle
