/// \file facelab/evaluation.hpp
/// Scoring the pipeline's outputs against the face lab's exact ground truth (the
/// demo's figures, issue 11): what a rendered capture was made from (the smooth
/// mesh and the camera), the true wrinkle height seen at each photo pixel,
/// synthesized vs true height (paper 3.3), tracked vs true blendshape weights and
/// head pose of a rendered performance (4.1), and a built rig vs the true rig (4).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/blendshape/rig_evaluation.hpp"
#include "wrinkle/camera.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/rig.hpp"

namespace wrinkle {

/// The wrinkle-free mesh a capture with `weights` was rendered from: the neutral's
/// topology and UVs with positions E = N + sum_i w_i B_i (Eq. 3), rig units and
/// frame, normals recomputed. Pair it with captureCamera(). Throws
/// InvalidInputError when weights.size() != rig.numShapes().
FaceMesh capturedMesh(const Rig& rig, const Eigen::VectorXd& weights);

/// The camera that saw a capture, for meshes in the rig's frame: the frame's
/// intrinsics and worldToCamera = headPose, so x_camera = headPose * (metresPerUnit * v)
/// as render() and ImageMapping::throughCamera expect. toJson() of it is the
/// camera JSON that `wrinkle-synth run --camera` reads.
Camera captureCamera(const CaptureFrame& frame);

/// The UV-space height image (mm) that renderCapture() shades for `weights`:
/// composeWrinkleHeight(*options.wrinkles, wrinkleActivation(rig.names, weights,
/// options.wrinkleRestAmplitude)); empty when options.wrinkles is not set.
cv::Mat captureWrinkleHeight(const Rig& rig, const Eigen::VectorXd& weights, const CaptureOptions& options);

/// The true height seen at each pixel of a render: for every covered pixel of
/// `clean` (triangleId >= 0) the UV of its surface point (barycentrics of `mesh`'s
/// per-corner UVs), then a bilinear sample of `uvHeightMm` (CV_32F, texel convention
/// of geometry/uv_raster.hpp). Returns CV_32F of the render's size, mm, 0 on the
/// background. Throws InvalidInputError when the mesh has no UVs, the height image is
/// empty or not CV_32F, or the buffers do not fit the mesh.
cv::Mat heightInImage(const FaceMesh& mesh, const RenderResult& clean, const cv::Mat& uvHeightMm);

/// Synthesized vs true height over the pixels of a mask (paper 3.3's output H_s).
struct HeightComparison {
    int pixels = 0;              ///< compared pixels: mask set and both heights finite
    double correlation = 0;      ///< Pearson correlation of the two heights there
    double rmseMm = 0;           ///< RMS of (synthesized - true) there
    double baselineRmseMm = 0;   ///< RMS of the true height there = the error of the wrinkle-free mesh (height 0)
    double synthRmsMm = 0, trueRmsMm = 0;  ///< RMS of each height there (trueRmsMm == baselineRmseMm)
    double gain = 0;             ///< least-squares scale s minimizing |s * synthesized - true| there
    int furrowPixels = 0;        ///< pixels of the whole image where the true height is below -furrowMm
    double furrowCoverage = 0;   ///< share of those furrow pixels inside the mask
    std::string report() const;  ///< one line
    nlohmann::json toJson() const;
};

/// Compares `synthMm` with `trueMm` (CV_32F, same size, mm, furrows negative) over
/// `mask` (CV_8U or CV_32F, nonzero = compared; empty = every pixel). `furrowMm` (> 0)
/// sets which true pixels count as furrows for the coverage. Throws InvalidInputError
/// on empty images, type or size mismatches, or furrowMm <= 0.
HeightComparison compareHeights(const cv::Mat& synthMm, const cv::Mat& trueMm, const cv::Mat& mask = cv::Mat(),
                                double furrowMm = 0.05);

/// A picture for people (the README's): labelled tiles side by side, cropped to
/// `crop` (empty = the box of the pixels where `trueMm` is nonzero, i.e. the face) and
/// scaled to `tileHeight` px: the photo, the true height, the synthesized height (both
/// as one colour map: blue = furrow, red = ridge, grey = 0, symmetric range from the
/// truth's 99.5th |h| percentile) and, when given, `rendered` (e.g. the wrinkled mesh
/// seen by the photo's camera). All inputs share one size; photo and rendered are
/// CV_8UC3, heights CV_32F mm. Throws InvalidInputError on size or type mismatches.
cv::Mat heightComparisonPicture(const cv::Mat& photo, const cv::Mat& trueMm, const cv::Mat& synthMm,
                                const cv::Mat& rendered = cv::Mat(), cv::Rect crop = cv::Rect(), int tileHeight = 320);

/// Blendshape weights and head poses per frame.
struct WeightTrack {
    std::vector<std::string> names;   ///< shape names (columns of weights)
    std::vector<double> timestamps;   ///< seconds, one per frame
    Eigen::MatrixXd weights;          ///< frames x names
    std::vector<Pose> poses;          ///< head -> camera (metres) per frame; empty when the file has none
    std::vector<std::string> status;  ///< face-track's per-frame status; empty for ground truth
};

/// Reads face-track run's tracking.csv ("frame,timestamp,tx,ty,tz,qw,qx,qy,qz,<names>...,status").
/// Throws IoError when the file cannot be read, InvalidInputError (file and line) on a bad header or row.
WeightTrack readTrackingCsv(const std::string& path);

/// Reads a facelab TUM sequence's ground truth: weights.csv ("timestamp,<names>...")
/// and, when present, groundtruth.txt ("timestamp tx ty tz qx qy qz qw"). Same errors.
WeightTrack readSequenceTruth(const std::string& dir);

/// Tracked vs true weights (paper 4.1, Eq. 2) and head pose, frames matched by timestamp.
struct TrackComparison {
    int frames = 0;                  ///< frames present in both (and tracked, see compareTracks)
    int shapes = 0;                  ///< shapes compared (names in both)
    double meanAbsWeight = 0, rmsWeight = 0, p95AbsWeight = 0, maxAbsWeight = 0;  ///< over frames x shapes
    double baselineMeanAbsWeight = 0;///< the same error for weights that are all 0 (a face that never moves)
    std::vector<std::pair<std::string, double>> perShapeMeanAbs;  ///< per shape, in the truth's order
    int poseFrames = 0;              ///< frames with both poses
    double meanRotationDeg = 0, maxRotationDeg = 0;   ///< angle of R_tracked^T R_true
    double meanTranslationMm = 0, maxTranslationMm = 0;
    std::string report() const;      ///< one line (+ a per-shape line for up to 20 shapes)
    nlohmann::json toJson() const;
};

/// Compares `tracked` with `truth`; frames whose timestamps agree within `timeToleranceS`.
/// With `trackedOnly`, only frames whose status is "ok" or "init" count (held,
/// lost and diverged frames are left out; truth without status counts as tracked). Throws
/// InvalidInputError when no frame or no shape name matches.
TrackComparison compareTracks(const WeightTrack& tracked, const WeightTrack& truth, double timeToleranceS = 1e-3,
                              bool trackedOnly = true);

/// A built rig vs the true rig, per shape (neutral first), over the truth's face
/// area (faceEvaluationVertices: no eyes, no mouth interior).
struct RigComparison {
    std::vector<std::pair<std::string, VertexErrorStats>> shapes;  ///< "neutral", then every built shape the truth has
    double worstMeanMm = 0, worstP95Mm = 0;
    bool aligned = false;            ///< a rigid alignment of the neutrals was removed first
    std::string report() const;      ///< several lines: one per shape, then the worst
    nlohmann::json toJson() const;
};

/// Compares `built` with `truth` (same topology: a rig built on the truth's
/// template). With `alignRigid`, the rigid transform that best maps the built neutral
/// onto the true one over the evaluation vertices is applied to every built shape
/// first (a rig's placement is arbitrary). Throws InvalidInputError on different
/// vertex counts, a truth without 68 landmarks or unknown units.
RigComparison compareRigs(const Rig& built, const Rig& truth, bool alignRigid = true);

}  // namespace wrinkle
