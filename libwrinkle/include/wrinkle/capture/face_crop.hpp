/// \file capture/face_crop.hpp
/// Face cropping from depth: the nearest surface blob is taken to be the head
/// (the user sits in front of the camera, paper section 4), and a box of head
/// size at its depth is cut around it.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/camera.hpp"

namespace wrinkle {

/// Options of cropFace. Sizes in metres.
struct FaceCropOptions {
    double minDepth = 0.2;         ///< m; nearer samples are ignored
    double maxDepth = 2.0;         ///< m; farther samples are ignored
    double headDepthRange = 0.15;  ///< m; samples up to this far behind the nearest surface belong to the head
    double headWidth = 0.22;       ///< m; box width at the head's depth
    double headHeight = 0.28;      ///< m; box height from the top of the head blob
    int minPixels = 500;           ///< fewer head pixels = no face
};

/// Where the head is.
struct FaceCropResult {
    bool found = false;
    cv::Rect box;           ///< head box in pixels (clipped to the image)
    cv::Mat mask;           ///< CV_8U, 255 for head pixels inside the box
    double nearestDepth = 0;///< m, robust nearest depth (1st percentile)
    int pixels = 0;         ///< head pixels in the mask
    std::string report() const;
};

/// Finds the head in `depth` (CV_32F metres). Never throws for an empty scene
/// (found = false); throws InvalidInputError for a non-CV_32FC1 image.
FaceCropResult cropFace(const cv::Mat& depth, const Intrinsics& k, const FaceCropOptions& options = {});

/// `depth` with every pixel outside `crop.mask` set to 0.
cv::Mat applyCrop(const cv::Mat& depth, const FaceCropResult& crop);

}  // namespace wrinkle
