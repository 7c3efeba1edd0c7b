/// \file facelab/landmark_calibration.hpp
/// Where a photo landmark detector puts the 68 points on a face model: the model's own
/// landmark vertices follow its authors' convention (ICT-FaceKit: brows on their upper
/// edge, ...), dlib's follow the iBUG annotators', a few mm apart. Renders of random
/// identities of the model (face lab, exact geometry) are given to the detector; each
/// inner landmark (17-67) it finds is carried to the model's mean face through the
/// rendered triangle and barycentrics; the average of those points within 5 mm of their
/// median (a robust centre: a point that slips onto another surface is dropped) picks
/// the nearest vertex of the triangles hit, which becomes that landmark's detector
/// vertex (a vertex of the skin that was seen, never one inside the mouth). Jaw landmarks (0-16) keep
/// the model's vertices: the fit matches them to the silhouette.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/model/face_model.hpp"

namespace wrinkle {

/// Options of calibrateDetectorLandmarks().
struct LandmarkCalibrationOptions {
    int renders = 20;              ///< random identities rendered
    double maxYawDeg = 15;         ///< each turned by up to this (uniform), pitch up to a third of it
    std::uint64_t seed = 1234;     ///< identities and poses (keep it apart from evaluation seeds)
    /// Give the detector photo-look renders (facelab/photo_look.hpp: painted brows, lips,
    /// eyes, a beard, specular skin, a textured background) instead of the plain one-albedo
    /// shading, on which the detector cannot see brows or lips and guesses them from the shape.
    bool photoLook = false;
};

/// What calibrateDetectorLandmarks() found.
struct LandmarkCalibration {
    std::vector<int> vertices;     ///< 68 detector landmark vertices (jaw: the model's)
    int rendersUsed = 0;           ///< renders the detector found a face in
    double meanShiftMm = 0;        ///< mean distance between the model's and the detector's inner vertices
    /// Per landmark (68): RMS distance (mm, on the mean face) of the detector's points from
    /// their mean over the renders, how far the detector wanders there (jaw: 0, not measured).
    std::vector<double> spreadMm;
    std::string report() const;
};

/// Renders `options.renders` people of `model` and runs `detector` on them. Throws
/// InvalidInputError when the model has no 68 landmark vertices, Error when the detector
/// finds no face in any render.
LandmarkCalibration calibrateDetectorLandmarks(const FaceModel& model, LandmarkDetector& detector,
                                               const LandmarkCalibrationOptions& options = {});

}  // namespace wrinkle
