/// \file blendshape/scan_fusion.hpp
/// Scan fusion for one held expression (paper section 4, after Weise et al. 2011
/// [25]): the user turns the head slightly while holding the expression; every
/// scan is registered onto the frontal one by fast projective point-to-plane ICP
/// (registration/rigid_icp.hpp), then all scans are merged into one smooth
/// organized cloud in the frontal view, with per-pixel robust outlier removal.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/capture/face_crop.hpp"
#include "wrinkle/capture/frame.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/registration/rigid_icp.hpp"

namespace wrinkle {
/// Options of fuseScans(): rigid ICP of each scan onto the frontal one, then a robust per-pixel merge.
struct ScanFusionOptions {
    int referenceFrames = 3;         ///< first usable frames averaged (motion-gated) into the frontal ICP target
    int passes = 2;                  ///< registration passes; pass 2 registers every scan onto the first fusion
    /// Scan-to-frontal ICP; more iterations than tracking (which is warm-started)
    /// because a turned scan starts 10-20 degrees away.
    ProjectiveIcpOptions icp = [] {
        ProjectiveIcpOptions o;
        o.iterations = {15, 15, 25};
        return o;
    }();
    double maxIcpRmse = 0.004;       ///< m; a scan registered worse than this is skipped
    double minInlierFraction = 0.25; ///< of its ICP source points; fewer inliers = scan skipped
    int minValidPixels = 2000;       ///< a frame with fewer valid depth pixels (in the face crop) is skipped
    bool cropFace = true;            ///< keep only the head (capture/face_crop.hpp) of every scan
    FaceCropOptions crop;
    double outlierSigmas = 2.5;      ///< per-pixel gate: |z - median| > this x 1.4826 MAD is an outlier
    double minOutlierGate = 0.0015;  ///< m; the gate is never tighter than this
    int minSamples = 2;              ///< pixels with fewer inlier samples stay empty
};

/// The merged cloud, organized in the frontal (first usable) scan's camera.
struct FusedScan {
    cv::Mat points;        ///< CV_32FC3 H x W, metres, frontal camera frame; z = 0 where empty
    cv::Mat samples;       ///< CV_16U inlier samples merged per pixel
    cv::Mat rgb;           ///< CV_8UC3 frontal colour image (empty for depth-only sources)
    Intrinsics intrinsics; ///< of the frontal scan
    std::vector<Eigen::Vector2d> landmarks;  ///< 2D landmarks of the frontal frame (pixels), may be empty
    int validPixels = 0;
    bool empty() const { return validPixels == 0; }
};
/// What fuseScans() returns: the merged cloud in the frontal camera and per-scan registration reports.
struct ScanFusionResult {
    FusedScan scan;
    std::vector<Pose> poses;          ///< per input frame: scan -> frontal camera (identity when skipped)
    std::vector<bool> used;           ///< per input frame
    std::vector<std::string> skipped; ///< one line per skipped frame ("frame 3: all-zero depth")
    int framesUsed = 0;
    double meanIcpRmse = 0;           ///< m, over used non-reference scans (last pass)
    int icpIterations = 0;            ///< total over all scans and passes
    double registrationSeconds = 0, fusionSeconds = 0;
    std::string report() const;
};

/// Fuses `frames` (one held expression; the first usable frame is the frontal
/// one). Bad frames (not ok, empty or all-zero depth, depth size differing from
/// the intrinsics or from the frontal frame, rgb size differing from the depth,
/// failed ICP) are skipped and listed, never thrown. When no frame is usable the
/// result's scan is empty (scan.empty()). Throws InvalidInputError for bad options.
ScanFusionResult fuseScans(const std::vector<Frame>& frames, const ScanFusionOptions& options = {});

/// The fused cloud as a triangle mesh in metres (frontal camera frame): two
/// triangles per 2 x 2 block of filled pixels whose depths differ by less than
/// `maxDepthJump` (m). Throws InvalidInputError when the scan is empty.
FaceMesh fusedScanMesh(const FusedScan& scan, double maxDepthJump = 0.01);

/// The 3D point at pixel (u, v) of the fused scan: the pixel ray at the median
/// depth of the filled pixels within `radius` px. Returns false when none is filled.
bool liftToScan(const FusedScan& scan, const Eigen::Vector2d& pixel, Eigen::Vector3d& point, int radius = 2);

}  // namespace wrinkle
