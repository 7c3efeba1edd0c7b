/// \file detect/landmarks.hpp
/// 68-point facial landmarks (iBUG 300-W / Multi-PIE order) behind one interface,
/// used to mask facial features before wrinkle detection (paper section 3.2,
/// "feature points detection in [23]"). Two sources: dlib's HOG face detector +
/// shape_predictor_68_face_landmarks.dat for photos, and the projected landmark
/// vertices of a fitted face mesh seen by a known camera (capture path, renders).
#pragma once

#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

/// Number of landmarks in the iBUG 68-point markup.
constexpr int kNumFaceLandmarks = 68;

/// 68 landmarks of one face in pixel coordinates, or none with a reason.
/// Index ranges: jaw 0-16, brows 17-21 / 22-26, nose 27-35, eyes 36-41 / 42-47,
/// outer lips 48-59, inner lips 60-67 (the image's left side first).
struct FaceLandmarks {
    std::vector<cv::Point2f> points;  ///< 68 points (x right, y down, pixels), or empty
    cv::Rect2f faceBox;               ///< the detector's face box (pixels); landmark box for meshes
    int facesFound = 0;               ///< faces the detector saw (the largest one is used unless asked otherwise)
    std::vector<cv::Rect2f> faceBoxes;///< every face the detector saw (pixels), largest first (dlib; else empty)
    int faceIndex = 0;                ///< which of faceBoxes the points belong to
    std::string source;               ///< "dlib", "mesh", "json" or "" (none)
    std::string reason;               ///< why `points` is empty (e.g. "no face found")
    double seconds = 0.0;             ///< wall time of detect()
    /// A per-landmark noise measure (pixels, 68, or empty): with DlibLandmarkOptions::mirrorAverage,
    /// the distance between landmark i of the direct run and of the mirrored run (mapped back),
    /// averaged over the boxes of boxJitter; `points` holds their mean. Where dlib's two readings
    /// of one face disagree, neither is to be trusted much: if the two runs' errors were
    /// independent and alike, the mean's error would have the spread's size (per coordinate,
    /// E|mean error|^2 = E spread^2 / 4 in all). Empty from every other source and without
    /// mirrorAverage. face_fit.hpp (FaceFitOptions::mirrorSpreadWeights) weights the fit by it.
    std::vector<float> mirrorSpread;

    bool found() const { return static_cast<int>(points.size()) == kNumFaceLandmarks; }
    /// Width of the landmarks' bounding box in pixels (0 when not found): the face
    /// size that relative margins refer to.
    double faceWidth() const;
    /// One line: "dlib: 68 landmarks, face 412x430 at (120,80), 0.05 s" or the reason.
    std::string report() const;
};

/// The iBUG 68-point left/right correspondence: the landmark that landmark `i` (0-67) becomes
/// when the face is mirrored horizontally (jaw 0 <-> 16, brow 17 <-> 26, eye corner 36 <-> 45,
/// mouth corner 48 <-> 54, ...; the points on the midline, 8, 27-30, 33, 51, 57, 62 and 66, map
/// to themselves). An involution. Throws InvalidInputError for `i` outside 0-67.
int mirroredLandmark(int i);

/// 68 points (iBUG order) of a face in an image `imageWidth` pixels wide, as they lie in that
/// image mirrored horizontally: x -> imageWidth - 1 - x (pixel centres), renumbered with
/// mirroredLandmark() so that the result is again in iBUG order. Mirroring twice gives the
/// points back. Throws InvalidInputError when there are not 68 points.
std::vector<cv::Point2f> mirrorLandmarks(const std::vector<cv::Point2f>& points, int imageWidth);

/// A source of 68 landmarks for an image. detect() never throws for "no face":
/// it returns FaceLandmarks with found() == false and a reason.
class LandmarkDetector {
public:
    virtual ~LandmarkDetector() = default;
    /// `image`: CV_8UC1/3/4 (BGR), any size. Throws InvalidInputError for an empty
    /// image or unsupported pixel type.
    virtual FaceLandmarks detect(const cv::Mat& image) = 0;
    /// Landmarks of the face in `faceBox` (pixels, in the detector's own box convention:
    /// FaceLandmarks::faceBox of an earlier detect()) without searching the image for a
    /// face, for tracking a face from frame to frame. The default ignores the box and
    /// calls detect(); dlib runs only its shape predictor on the box. Throws as detect().
    virtual FaceLandmarks detectInBox(const cv::Mat& image, const cv::Rect2f& faceBox) {
        (void)faceBox;
        return detect(image);
    }
    /// A face search limited to `region` (pixels, clipped to the image) on a copy of it scaled
    /// by `searchScale` (0 < s <= 1: a face known to be large is found at a lower resolution),
    /// then the landmarks of the largest face at full resolution, in image pixels: finds a
    /// tracked face again near where it was, at a fraction of a whole-image search's cost.
    /// The default runs detect() on the crop at full size and shifts its result. Throws as
    /// detect(), and InvalidInputError for a scale outside (0, 1].
    virtual FaceLandmarks detectInRegion(const cv::Mat& image, const cv::Rect& region, double searchScale);
};

/// Default model path (Debian libdlib-data).
std::string defaultLandmarkModelPath();
/// The user's cache folder for derived files: $XDG_CACHE_HOME/libwrinkle when
/// XDG_CACHE_HOME is an absolute path, else $HOME/.cache/libwrinkle; "" when neither is set.
std::string defaultCacheDir();
/// Options of the dlib landmark detector (HOG face detector + 68-point shape predictor).
struct DlibLandmarkOptions {
    std::string modelPath = defaultLandmarkModelPath();  ///< shape_predictor_68_face_landmarks.dat
    int maxDetectSide = 1000;  ///< the HOG detector runs on a copy scaled so its longer side is at most this (px; 0 = full size)
    int upsampleSmall = 1;     ///< pyramid up-steps tried when no face is found in an image whose longer side < 800 px
    int faceIndex = 0;         ///< several faces: landmarks of this one, largest first (0 = the largest)
    /// Load the model from a compact copy in `cacheDir` (about 0.1 s instead of dlib's ~1 s
    /// deserialization). The copy is made from the model file on first use, named after its
    /// path and checked against its size and modification time and a checksum; a missing,
    /// stale or damaged copy is replaced from the model file (same predictor, same landmarks).
    /// The model itself is never copied anywhere else. false: always dlib's deserialization.
    bool useCache = true;
    std::string cacheDir;      ///< "" = defaultCacheDir() (no cache when that is "" too)
    /// > 0: the shape predictor runs only its first this-many cascade levels (dlib's 68-point
    /// model has 15 of 500 trees each; the cost is about proportional). 0 = all. The late levels
    /// move the points by fractions of a pixel; face-track run uses 12 (useDlibTrackingOptions,
    /// track/rgb_landmarks.hpp, with the measurements), the photo pipeline all of them.
    int cascadeLevels = 0;
    /// Test-time augmentation of the shape predictor: it runs also on the image mirrored
    /// horizontally (with the box mirrored), and the mirrored run's points, mapped back through
    /// mirrorLandmarks(), are averaged with the direct ones. About twice the predictor's cost
    /// (a few ms; the face search is not repeated). The predictor's errors on the two sides of
    /// a face are partly independent and partly mirror-asymmetric: the average removes the
    /// predictor's own asymmetry (not the scene's: a light from one side flips with the image).
    /// Off by default: on face_fit_bench --photo-look (seeds 21 / 5 / 33 / 44 / 77) the fitted
    /// face's error went 2.36 / 2.21 / 2.35 / 2.15 / 2.27 -> 2.27 / 2.27 / 2.29 / 2.07 / 2.31 mm.
    bool mirrorAverage = false;
    /// Test-time augmentation over boxes: besides the detector's box, the predictor runs on
    /// this many more boxes, scaled by 1 +- boxJitterScale and shifted by +- boxJitterScale of
    /// the box size (a fixed pattern, no randomness), and the points of all of them are averaged
    /// (with mirrorAverage, each box mirrored too). 0 = the detector's box only; at most 10
    /// (the pattern's length: more are ignored).
    int boxJitter = 0;
    double boxJitterScale = 0.05;  ///< see boxJitter
};

/// dlib's HOG frontal face detector + 68-point shape predictor. The model (about
/// 100 MB; ~1 s through dlib, ~0.1 s from the cache, see DlibLandmarkOptions::useCache)
/// is loaded once in the constructor; detect() can be called many times.
/// Throws IoError naming the file when the model is missing or unreadable, and
/// wrinkle::Error when libwrinkle was built without dlib (WRINKLE_HAVE_DLIB == 0).
class DlibLandmarkDetector : public LandmarkDetector {
public:
    explicit DlibLandmarkDetector(const DlibLandmarkOptions& options = {});
    ~DlibLandmarkDetector() override;
    DlibLandmarkDetector(const DlibLandmarkDetector&) = delete;
    DlibLandmarkDetector& operator=(const DlibLandmarkDetector&) = delete;
    FaceLandmarks detect(const cv::Mat& image) override;
    /// The shape predictor alone on `faceBox` (about 1 ms; the HOG search of a 640x480
    /// frame takes about 9 ms); only the box's surroundings are converted. A box
    /// outside the image or smaller than 16 px gives found() == false with a reason.
    FaceLandmarks detectInBox(const cv::Mat& image, const cv::Rect2f& faceBox) override;
    /// The HOG search on the region scaled by `searchScale` (no upsampling), then
    /// detectInBox() on the largest face's box mapped back to full resolution. With a face
    /// about 100 px wide in the scaled region, a few ms less than a 640x480 search.
    FaceLandmarks detectInRegion(const cv::Mat& image, const cv::Rect& region, double searchScale) override;
    /// Seconds the model took to load.
    double loadSeconds() const;
    /// How the model was loaded, one line: "cache FILE", or "dlib FILE" with why the cache
    /// was not used (off, none yet, stale, damaged: the reason) and whether it was (re)written.
    const std::string& loadReport() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// Projects mesh vertices `landmarkVertices` (68 indices, e.g. Rig::landmarkVertices)
/// with `camera` (mesh units must match the camera's translation units).
/// Returns found() == false with a reason when a landmark lies behind the camera.
/// Throws InvalidInputError when there are not 68 indices or one is out of range.
FaceLandmarks projectMeshLandmarks(const Eigen::MatrixX3d& vertices, const std::vector<int>& landmarkVertices,
                                   const Camera& camera);

/// Landmarks of a fitted mesh seen by a known camera; detect() ignores the pixels
/// (it checks only that the image has the camera's size, when the camera has one).
class MeshLandmarkDetector : public LandmarkDetector {
public:
    MeshLandmarkDetector(FaceMesh mesh, std::vector<int> landmarkVertices, Camera camera);
    FaceLandmarks detect(const cv::Mat& image) override;

private:
    FaceMesh mesh_;
    std::vector<int> landmarkVertices_;
    Camera camera_;
};

/// 68 iBUG mesh vertex indices from JSON: a bare array of integers,
/// {"idx_to_landmark_verts": [...]} (ICT-FaceKit vertex_indices.json) or
/// {"landmarks": [...]}. With numVertices > 0 every index must lie in
/// [0, numVertices). Throws InvalidInputError whose message starts with `what`
/// (a file name) for another form, a count other than 68 or an index out of range.
std::vector<int> landmarkVerticesFromJson(const nlohmann::json& j, const std::string& what = "landmark vertices",
                                          int numVertices = 0);

/// JSON: {"points": [[x,y] x 68], "face_box": [x,y,w,h], "source": ..., "mirror_spread": [68]
/// (only when FaceLandmarks::mirrorSpread is set)}.
nlohmann::json toJson(const FaceLandmarks& landmarks);
/// Accepts the form above or a bare array of 68 [x,y] pairs; throws
/// InvalidInputError naming `what` when it is not 68 finite points, or when a "mirror_spread"
/// is there but not 68 finite numbers >= 0.
FaceLandmarks landmarksFromJson(const nlohmann::json& j, const std::string& what = "landmarks");

}  // namespace wrinkle
