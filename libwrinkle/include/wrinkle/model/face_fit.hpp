/// \file model/face_fit.hpp
/// Fitting a morphable face (face_model.hpp) to one photo's 68 landmarks: identity
/// coefficients (regularized toward the mean face), bounded expression weights
/// (each in [0, 1], regularized toward 0), head pose and focal length, so that a
/// plain photo of a person gives that person's face mesh and a camera for it.
///
/// The 17 jaw-contour landmarks of a photo lie on the face's outline, which moves
/// over the skin as the head turns; they are matched to the model's silhouette
/// (as in eos, Huber et al. 2016): after each solve, each jaw landmark takes the
/// vertex of a band of candidates across the model's jaw line that lies on the
/// current occluding contour and projects nearest to it (the fixed vertex stays where it
/// projects nearer than every contour vertex). Given the photo, the whole outer contour
/// (FaceFitOptions::outlineRegion) is matched to the photo's edges the same way. Inner landmarks keep
/// their fixed vertices (the model's detectorLandmarkVertices when it has them). Given the
/// photo, its shading joins too (analysis by synthesis at the vertices: Lambertian skin of
/// one albedo under a fitted light). With a depth image of the photo's pixels a
/// point-to-depth term joins the landmarks.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/model/face_model.hpp"

namespace wrinkle {

/// Which model vertices may match the photo's outline (FaceFitOptions::image).
enum class OutlineRegion {
    Face,  ///< chin to above the brows, in front of the ears (a photo: hair, ears, collars hide the rest)
    Head,  ///< every vertex off the mesh's border (a bald render against a plain background)
    /// Face and the neck below the chin (any depth; the mesh's cut border stays out, as
    /// everywhere): the neck is the worst-fitted part (face_fit_bench FIT_STATS, seed 21: 5.8 mm
    /// against 1.5-2.9 elsewhere) and the landmarks say nothing about it. Opt-in: with
    /// outlineWeight 0.5 and outlineColour, face_fit_bench --photo-look seeds 21/5/33/44/77
    /// 2.36/2.21/2.35/2.15/2.27 -> 2.10/2.12/2.29/2.23/2.19 mm; with shadingChannel 2,
    /// landmarkRobust 2.385 and mirror-averaged dlib too 1.97/1.98/2.01/1.75/2.19 (mean 1.98),
    /// (the same with the Face region, the defaults: 2.03/2.08/2.04/1.97/2.21, mean 2.07),
    /// plain renders 1.19/1.17/1.04 -> 1.16/1.07/0.96; but the Biden portrait's fit is less
    /// stable (half size / mirrored 0.55 / 0.48 -> 1.59 / 1.16 mm apart; the Face region's
    /// 0.44 / 0.46): a collar and the shirt's edges stand where the neck's outline would be.
    FaceAndNeck,
};

/// How the fit uses the landmarks' mirror spread (FaceLandmarks::mirrorSpread, dlib's direct
/// against its mirrored run) as their noise: see mirrorSpreadWeights().
enum class MirrorSpreadWeighting {
    Off,          ///< every landmark at the nominal noise (landmarkSigma)
    PerLandmark,  ///< each landmark at its own measured noise
    PerImage,     ///< every landmark at the image's pooled noise (the mean of the squared spreads)
    /// The image's pooled noise (as PerImage) as the landmark sigma itself: the landmarks and the
    /// outline (weighed in the landmarks' sigma) lose weight together against the priors
    /// (identity, expression, focal); the shading keeps its own scale (its residuals' robust sigma).
    PerImageAllTerms,
};

/// Options of fitFaceModel().
struct FaceFitOptions {
    int identityModes = -1;          ///< identity modes fitted (-1 = all of the model's)
    bool fitExpressions = true;      ///< false: neutral expression
    /// Landmark noise, as a share of the landmarks' bounding-box width (dlib on a photo: about 1 %).
    double landmarkSigma = 0.01;
    /// Prior std of an identity coefficient (the ICT modes are about one std each; 0.5 = a
    /// stronger pull to the mean face, measured best on face-lab renders: face_fit_bench). With
    /// identityFromNoise only the first solve's; the later ones' from the landmarks' noise.
    double identitySigma = 0.5;
    /// The identity prior's strength from this image's own landmark noise (opt-in; false:
    /// identitySigma throughout). After each solve the landmarks' noise is estimated from their
    /// residuals, kappa^2 = RSS / (n - gamma) in units of each landmark's nominal noise
    /// (landmarkSigma over its jaw / brow / robust weight), gamma the degrees of freedom the fit
    /// spends on the landmarks (the trace of the landmark rows' share of the Gauss-Newton
    /// matrix), and the next solve's identity prior std is identityModelSigma / kappa: the fit
    /// with the landmarks at their measured noise and the model's own identity prior, scaled by
    /// kappa^2 so that the outline and shading keep their weights relative to the landmarks. The
    /// first solve uses identitySigma. On iid landmark noise the estimate is within a few per
    /// cent (face_fit_test). Not the default: on face_fit_bench --photo-look it gains on the
    /// issue's five seeds 21 / 5 / 33 / 44 / 77 (1.97 / 1.96 / 1.97 / 1.92 / 2.11 ->
    /// 1.89 / 1.97 / 2.00 / 1.81 / 2.02 mm) but not on eight others (8 / 91 / 12 / 60 / 3 / 50 /
    /// 66 / 99: 2.05 / 2.04 / 1.86 / 1.57 / 2.22 / 1.90 / 2.13 / 2.26 -> 2.03 / 1.99 / 1.98 /
    /// 1.64 / 2.28 / 1.88 / 2.09 / 2.45, mean +0.04; 13 seeds 2.00 either way): dlib's errors lie
    /// mostly in the model's span, the fit absorbs them, and the residual does not see them
    /// (the estimate comes out at 0.5-1 of the nominal noise, prior std 0.85-1.9, on renders
    /// whose dlib error is 2-5 % of the face width). Plain renders (seeds 21 / 5 / 33) 1.02 /
    /// 1.17 / 1.00 -> 0.99 / 1.10 / 0.99; Biden's half size / mirrored fits 0.44 / 0.41 -> 0.57
    /// / 0.47 mm from the full-size one.
    bool identityFromNoise = false;
    /// Prior std of an identity coefficient at the nominal landmark noise (identityFromNoise):
    /// the ICT modes' own, about 1 (the face lab draws identities as N(0, 1)).
    double identityModelSigma = 1.0;
    double expressionSigma = 0.1;    ///< prior std of an expression weight (small: the fit cannot tell a smile from a wide mouth)
    /// Optional per-landmark weights (68, relative to 1; empty = all 1), e.g. the inverse of
    /// how far the detector wanders at each landmark; multiplied with jawWeight on the jaw and
    /// browWeight on the brows.
    std::vector<double> landmarkWeights;
    /// Landmark weights from their mirror spread (FaceLandmarks::mirrorSpread; ignored when the
    /// landmarks have none), multiplied with landmarkWeights: see mirrorSpreadWeights(). Opt-in:
    /// on face_fit_bench --photo-look (13 seeds 21/5/33/44/77/8/91/12/60/3/50/66/99, mean 2.00 mm
    /// off) PerLandmark / PerImage / PerImageAllTerms give 1.98 / 1.97 / 1.98 mm (better on 9 of 13),
    /// plain renders (seeds 21/5/33, 1.02/1.17/1.00 off) 0.98/1.17/1.01, 1.00/1.15/0.97; but the
    /// Lee Perry-Smith scan (face_fit_scan_bench, 1.48 mm off) goes to 1.51 / 1.50 / 1.50 mm and
    /// Biden's half-size / mirrored fits (0.44 / 0.41 mm apart off) 1.37 / 0.63, 0.67 / 0.50,
    /// 0.80 / 0.45: the spread has a floor in pixels, not in face widths (Biden: RMS inner / jaw
    /// spread 2.11 / 3.53 px at a face 281 px wide, 1.38 / 3.60 px at half size), so the weights
    /// change with the photo's resolution.
    MirrorSpreadWeighting mirrorSpreadWeighting = MirrorSpreadWeighting::Off;
    double jawWeight = 0.3;          ///< weight of the 17 jaw landmarks (outline, less certain) vs the inner ones
    /// Weight of the 10 brow landmarks (17-26) vs the other inner ones (multiplies
    /// landmarkWeights): a detector follows the brows' hair, which sits differently on the
    /// skull from person to person (and from the plain renders the detector vertices were
    /// calibrated on). 0.3: face_fit_bench --photo-look seeds 21 / 5 / 33 / 44 / 77 from
    /// 2.79 / 2.85 / 2.49 / 2.34 / 3.06 mm (weight 1) to 2.72 / 2.56 / 2.37 / 2.24 / 3.09 mm,
    /// the plain face-lab renders 1.23 -> 1.19 mm; on the Biden portrait the landmark RMS
    /// (over all 68, brows included) grows from 6.27 to 6.90 px.
    double browWeight = 0.3;
    /// Robust landmark weights (iteratively reweighted least squares, 0 = off): from the second
    /// contour round on, each inner landmark (17-67) is weighted by the Cauchy weight
    /// 1 / (1 + (r / (landmarkRobust * s))^2) of its reprojection distance r after the last solve,
    /// s the robust scale of those distances (their median / 1.1774, the median of a 2-D Gaussian's
    /// radius, and at least the landmark noise), so that one gross detector miss (a mouth read on
    /// the upper lip) no longer drags the face. 2.385: the Cauchy constant of 95 % efficiency.
    /// Alone on face_fit_bench --photo-look (seeds 21 / 5 / 33 / 44 / 77) 2.385 gave
    /// 2.32 / 2.26 / 2.33 / 2.11 / 2.31 mm against 2.36 / 2.21 / 2.35 / 2.15 / 2.27 (its misses
    /// move a whole group of points, which a per-point weight cannot single out); Biden 6.95 px
    /// landmark RMS against 6.90. The default (2.385) with the colour outline (outlineWeight,
    /// outlineColour), the red shading channel and mirror-averaged dlib (the CLI's default):
    /// 2.03 / 2.08 / 2.04 / 1.97 / 2.21 mm (mean 2.27 -> 2.07), see outlineWeight.
    double landmarkRobust = 2.385;
    /// Extra contour rounds (each a solve) when landmarkRobust > 0, so that the weights settle.
    int robustRounds = 0;
    bool contour = true;             ///< match jaw landmarks to the model's silhouette
    bool fitFocal = true;            ///< fit the focal length (else keep focalPx)
    double focalPx = 0;              ///< start (and prior centre) of the focal length; 0 = 1.2 x the longer image side
    double focalSigma = 0.35;        ///< prior std of log(focal / focalPx)
    int outerIterations = 4;         ///< contour re-assignments (each followed by a solve)
    int innerIterations = 15;        ///< Levenberg-Marquardt steps per solve
    /// Optional depth of the photo's pixels (CV_32F metres, 0 = invalid, the photo's size and
    /// camera): point-to-depth residuals on a sample of visible face vertices.
    cv::Mat depth;
    double depthSigmaMm = 3.0;       ///< depth noise (Kinect at 0.6 m: a few mm)
    double depthWeight = 1.0;        ///< depth term's total weight relative to the landmarks
    /// Optional photo the landmarks came from (CV_8UC3 BGR or CV_8UC1, the image's size): the
    /// face's outline in it (the strongest edge across the model's outer occluding contour,
    /// searched along the contour's normal after each solve) pulls the contour onto it, a
    /// point-to-line residual per contour vertex.
    cv::Mat image;
    /// Outline term's total weight relative to the landmarks (0 = off, the default): on face-lab
    /// renders (bald, black background) 1 lowers the error (face_fit_bench 2.43 -> 2.16 mm without
    /// shading, nothing more with it); on a real photo hair, ears and the background's edges made
    /// the fit less stable (Biden mirrored: 0.86 -> 2.44 mm apart, grey edges, weight 1). 0.5
    /// with outlineColour, shadingChannel 2, landmarkRobust 2.385 and mirror-averaged dlib
    /// (DlibLandmarkOptions::mirrorAverage, `wrinkle-synth run`'s default), the defaults since:
    /// face_fit_bench --photo-look seeds 21 / 5 / 33 / 44 / 77 2.36 / 2.21 / 2.35 / 2.15 / 2.27 ->
    /// 2.03 / 2.08 / 2.04 / 1.97 / 2.21 mm (mean 2.27 -> 2.07), the plain renders (seeds 21 / 5 /
    /// 33) 1.19 / 1.17 / 1.04 -> 1.13 / 1.11 / 0.94; Biden half size / mirrored 0.55 / 0.48 ->
    /// 0.44 / 0.46 mm apart, landmark RMS 6.90 -> 6.77 px.
    double outlineWeight = 0.5;
    double outlineSearch = 0.05;     ///< how far an edge is looked for, each way, as a share of the face width
    double outlineSmooth = 0.006;    ///< Gaussian sigma of the edge image, as a share of the face width
    OutlineRegion outlineRegion = OutlineRegion::Face;
    /// The outline's edges from the colour gradient of a BGR photo (sqrt of the sum over the
    /// channels of each one's squared gradient across the contour) instead of the grey image's:
    /// skin against a background of about its own grey still makes an edge (see outlineWeight).
    bool outlineColour = true;
    /// Outline edges farther than this many robust standard deviations of their distances
    /// (median-based, at least landmarkSigma's) are dropped each round (0 = keep all); the rest
    /// are Huber-weighted beyond landmarkSigma.
    double outlineTrim = 2.5;
    /// Weight of the photo's shading (with image) relative to the landmarks (0 = off): visible
    /// skin vertices inside the landmarks (eyes, brows, nostrils, lips left out), Lambertian skin
    /// of one albedo under a light of 9 spherical harmonics fitted after each solve; each
    /// vertex's photo intensity against the light's prediction from its normal (times a smooth
    /// local albedo, highlights left out: shadingAlbedoSmooth, shadingHighlightTrim).
    /// 1: measured on face-lab renders of seeds apart from face_fit_bench's (0.5-4 within 0.1 mm there).
    double shadingWeight = 1.0;
    double shadingSmooth = 0.005;    ///< Gaussian sigma of the shading image, as a share of the face width
    int shadingSamples = 800;        ///< at most this many skin vertices (800 with shadingNeck: see there; 400 before)
    /// Gaussian sigma (share of the face width) of a smooth albedo map fitted with the light each
    /// round (the photo's ratio to the light's prediction around each sample; 0 = one albedo):
    /// blotches, a beard or make-up then no longer read as shape. 0.1 with shadingHighlightTrim
    /// 2.5: on face_fit_bench --photo-look (renders that break the one-albedo Lambertian model)
    /// landmarks only -> one albedo -> this: seed 21 3.28 -> 2.92 -> 2.79 mm, seed 5 3.02 -> 3.11
    /// -> 2.85 mm; on the plain face-lab renders (the one-albedo model exactly) 0.98 -> 1.23 mm.
    double shadingAlbedoSmooth = 0.1;
    /// Samples brighter than the light's prediction by more than this many robust sigmas (a
    /// specular highlight) are left out of the shading term each round (0 = keep all, Huber only).
    double shadingHighlightTrim = 2.5;
    /// Which channel of a BGR photo the shading term reads (0 blue, 1 green, 2 red; -1 = the
    /// grey of all three). Red is nearer one albedo on skin (blood and melanin blotches darken
    /// green and blue most): face_fit_bench --photo-look seeds 21/5/33/44/77 grey 2.36/2.21/
    /// 2.35/2.15/2.27 mm, red 2.25/2.23/2.24/2.06/2.28 (mean 2.27 -> 2.21), but the plain
    /// renders (seeds 21/5/33) 1.19/1.17/1.04 -> 1.25/1.15/1.05 and Biden's landmark RMS 6.90
    /// -> 6.70 px with |identity| 1.85 -> 2.40 (alone). With the colour outline, robust
    /// landmarks and mirror-averaged dlib the plain renders gain too (see outlineWeight): the
    /// default since.
    int shadingChannel = 2;
    /// The shading term reads the neck under the jaw too, down this share of the face width
    /// below the jaw landmarks (0 = off): the neck is the worst-fitted part of the face (the
    /// landmarks say nothing about it; face_fit_bench FIT_STATS seed 5: 6.9 mm against 1.1-2.4
    /// elsewhere). 0.3 with shadingSamples 800 (the defaults since; before 0 and 400):
    /// face_fit_bench --photo-look seeds 21/5/33/44/77 2.03/2.08/2.04/1.97/2.21 ->
    /// 1.97/1.96/1.97/1.92/2.11 mm (mean 2.07 -> 1.99; 800 samples without the neck 2.05/2.03/
    /// 2.01/1.95/2.21 with 600); plain renders 1.13/1.11/0.94 -> 1.02/1.17/1.00; Biden half size /
    /// mirrored 0.44/0.46 -> 0.44/0.41 mm apart, landmark RMS 6.77 -> 6.84 px; 0.4: 1.98 mm
    /// mean but plain seed 5 1.21 and Biden 0.77/0.70.
    double shadingNeck = 0.3;
};

/// What fitFaceModel() found.
struct FaceFit {
    Eigen::VectorXd identity;        ///< coefficients of the model's first identity modes
    Eigen::VectorXd expression;      ///< one weight per rig shape, in [0, 1]
    Camera camera;                   ///< photo camera: intrinsics (fx = fy, centred) and the fitted head pose
    FaceMesh mesh;                   ///< the fitted person with the fitted expression (model units, UVs, normals)
    Rig person;                      ///< the fitted person's rig (neutral = identity only, expression deltas kept)
    std::vector<int> landmarkVertices;  ///< vertices matched to the 68 landmarks at the end (jaw: silhouette)
    double rmsPx = 0;                ///< landmark reprojection RMS (all 68), pixels
    double rmsInnerPx = 0;           ///< the same over the 51 inner landmarks
    double landmarkNoisePx = 0;      ///< identityFromNoise: the last landmark noise estimate (px, at weight 1), else 0
    double identitySigma = 0;        ///< the identity prior's std the last solve used
    double landmarkDof = 0;          ///< identityFromNoise: the degrees of freedom the fit spent on the landmarks
    double initialRmsPx = 0;         ///< mean face, rigid pose only (the camera-fit baseline)
    int iterations = 0;              ///< Levenberg-Marquardt steps taken
    double seconds = 0;
    /// One line: RMS, focal, identity norm, strongest expressions, time.
    std::string report() const;
};

/// Fits `model` (units known; landmarkVertices 68) to `landmarks` (68, iBUG order) of
/// an image of `imageSize`. Throws InvalidInputError when the landmarks are not found
/// or the model has no 68 landmark vertices, SolverError when the start pose fails.
FaceFit fitFaceModel(const FaceModel& model, const FaceLandmarks& landmarks, cv::Size imageSize,
                     const FaceFitOptions& options = {});

/// The IRLS weights of FaceFitOptions::landmarkRobust: for 68 landmarks `points` and the
/// model's projections `projected` of them (pixels), 1 on the jaw (0-16) and, on the inner
/// landmarks, the Cauchy weight 1 / (1 + (r / (c s))^2) of each distance r, s = max(sigmaPx,
/// median inner r / 1.1774). Throws InvalidInputError unless both have 68 points and c, sigmaPx > 0.
std::vector<double> robustLandmarkWeights(const std::vector<Eigen::Vector2d>& projected,
                                          const std::vector<cv::Point2f>& points, double sigmaPx, double c);

/// Landmark weights (68, relative to 1, as FaceFitOptions::landmarkWeights) from dlib's mirror
/// spread d_i (FaceLandmarks::mirrorSpread, pixels) as a noise estimate: the spread sees the part of
/// the detector's error that differs between the direct and the mirrored run (independent and
/// alike, it makes the averaged point's error E d^2 / 8 per coordinate), not the part the two
/// runs share, which stays at the nominal sigmaPx. The two add in variance: landmark i's noise
/// is sigma_i^2 = sigmaPx^2 + d_i^2 / 8 and its weight sigmaPx / sigma_i (1 where the runs agree).
/// PerImage pools the 68 d_i^2 into their mean first (one weight for all, the image's noise),
/// PerLandmark keeps each; Off and PerImageAllTerms (which fitFaceModel() applies to its sigma
/// instead: sigmaPx times 1 / the PerImage weight) give all 1. Throws InvalidInputError unless `spread` has 68
/// finite values >= 0 and sigmaPx > 0.
std::vector<double> mirrorSpreadWeights(const std::vector<float>& spread, double sigmaPx, MirrorSpreadWeighting how);

/// Mean vertex distance (model units) between `a` and `b` after the similarity
/// transform (rotation, translation, scale) that best maps a onto b, over `vertices`
/// (empty = all). How fitted faces are scored against the true one.
double alignedMeanVertexError(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b,
                              const std::vector<int>& vertices = {});

}  // namespace wrinkle
