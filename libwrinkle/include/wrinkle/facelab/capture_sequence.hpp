/// \file facelab/capture_sequence.hpp
/// Weight and pose trajectories for a rig, written as TUM RGB-D folders with
/// ground truth, and the "turn your head slightly while holding the expression"
/// scan sets that blendshape construction needs.
///
/// TUM folder layout: rgb/<t>.png (8-bit BGR), depth/<t>.png (16-bit, 5000 per
/// metre, 0 = invalid), rgb.txt and depth.txt ("timestamp path" lines, '#' comments),
/// groundtruth.txt ("timestamp tx ty tz qx qy qz qw": the HEAD pose in the fixed
/// camera frame, head -> camera, metres; not a moving-camera pose), weights.csv
/// ("timestamp,<name>,..."), capture.json (intrinsics, rig names/units, options, seed),
/// intrinsics.json (the camera, as the TUM reader reads it).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/progress.hpp"

namespace wrinkle {
/// Shape of a weight / pose trajectory.
enum class TrajectoryKind {
    SmoothRandom,  ///< sums of random slow sinusoids on a few active shapes and on the pose
    Sweep          ///< scripted: each shape in turn ramps 0 -> peak -> 0 while the head sways
};
/// Options of makeTrajectory(); angles in degrees, distances in metres unless noted.
struct TrajectoryOptions {
    TrajectoryKind kind = TrajectoryKind::SmoothRandom;
    int frames = 60;
    double fps = 30.0;
    double startTime = 1.0;        ///< timestamp of frame 0, seconds
    double distanceM = 0.7;        ///< head centre distance
    double maxWeight = 0.9;        ///< peak weight
    int activeShapes = 4;          ///< SmoothRandom: shapes that move (random subset)
    /// SmoothRandom: the shapes that move, by rig name, instead of a random subset
    /// (e.g. only those a personalized rig has); an unknown name throws InvalidInputError.
    std::vector<std::string> shapes;
    double maxYawDeg = 12.0, maxPitchDeg = 8.0, maxRollDeg = 4.0;
    double maxTranslationMm = 15.0;
    double periodSeconds = 2.0;    ///< SmoothRandom: shortest period; Sweep: seconds per shape
    std::uint64_t seed = 1;
};
/// Per-frame timestamps (s), rig weights and head poses (head -> camera, metres).
struct Trajectory {
    std::vector<double> timestamps;
    std::vector<Eigen::VectorXd> weights;  ///< per frame, rig.numShapes()
    std::vector<Pose> headPoses;           ///< per frame, head -> camera
};

/// A smooth trajectory for `rig`. Throws InvalidInputError on frames < 1, fps <= 0 or
/// an unknown name in options.shapes.
Trajectory makeTrajectory(const Rig& rig, const TrajectoryOptions& options = {});

/// Renders every frame of `trajectory` and writes the TUM folder `dir` (created).
/// Frame i uses noise seed `seed + i`. Throws IoError when a file cannot be written.
void writeTumSequence(const std::string& dir, const Rig& rig, const Trajectory& trajectory,
                      const CaptureOptions& options = {}, std::uint64_t seed = 1,
                      const ProgressCallback& progress = {});
/// The views of one held expression in writeScanSet() (angles in degrees, distance in metres).
struct ScanSetOptions {
    std::vector<double> yawsDeg{0.0, -20.0, 20.0, 0.0, 0.0};   ///< one view per entry (front first)
    std::vector<double> pitchesDeg{0.0, 0.0, 0.0, -12.0, 12.0}; ///< same length as yawsDeg
    int framesPerView = 3;         ///< still frames per view (independent noise) for temporal averaging
    double distanceM = 0.7;
};

/// For each named expression (weight 1, "neutral" = all zero) writes
/// `dir`/<name>/ as a TUM folder of the views. Throws InvalidInputError on an
/// unknown name or mismatched yaw/pitch lists.
void writeScanSet(const std::string& dir, const Rig& rig, const std::vector<std::string>& expressions,
                  const ScanSetOptions& scan = {}, const CaptureOptions& options = {}, std::uint64_t seed = 1,
                  const ProgressCallback& progress = {});

}  // namespace wrinkle
