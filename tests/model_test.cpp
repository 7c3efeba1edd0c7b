// model/: the compact face model file (round trip, refusal of damaged files), the
// repository's default data, the morphable fit on projected landmarks, and the height
// scale from shading (pipeline/height_from_shading.hpp) on a synthetic furrow.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/landmark_calibration.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/model/face_fit.hpp"
#include "wrinkle/model/face_model_io.hpp"
#include "wrinkle/pipeline/height_from_shading.hpp"

using namespace wrinkle;

namespace {

FaceModel tinyModel() {
    FaceModel m;
    m.name = "tiny";
    m.rig.neutral = test::unitQuad();
    m.rig.neutral.units = "cm";
    m.rig.neutral.uvs = m.rig.neutral.vertices.leftCols<2>();
    m.rig.neutral.uvTriangles = m.rig.neutral.triangles;
    m.rig.names = {"smile", "blink"};
    m.rig.deltas = {Eigen::MatrixX3d::Constant(4, 3, 0.25), Eigen::MatrixX3d::Random(4, 3)};
    m.rig.landmarkVertices = {0, 2};
    m.rig.rigidVertices = {1};
    m.identityModes = {Eigen::MatrixX3d::Random(4, 3) * 0.1};
    m.identityNames = {"identity000"};
    return m;
}

std::string readAll(const std::string& p) {
    std::ifstream is(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(is), {});
}

void expectRefused(const std::string& bytes, const std::string& needle) {
    try {
        parseFaceModel(bytes, "x.wfm");
        FAIL() << "accepted a damaged file (expected '" << needle << "')";
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("x.wfm"), std::string::npos) << e.what();
    }
}

}  // namespace

TEST(FaceModelFile, RoundTripWithinQuantization) {
    const auto dir = test::tempDir("wfm");
    const FaceModel m = tinyModel();
    writeFaceModel((dir / "m.wfm").string(), m);
    const FaceModel r = readFaceModel((dir / "m.wfm").string());
    EXPECT_EQ(r.rig.neutral.units, "cm");
    EXPECT_EQ(r.rig.names, m.rig.names);
    EXPECT_EQ(r.identityNames, m.identityNames);
    EXPECT_EQ(r.rig.landmarkVertices, m.rig.landmarkVertices);
    EXPECT_EQ(r.rig.rigidVertices, m.rig.rigidVertices);
    EXPECT_EQ(r.rig.neutral.triangles, m.rig.neutral.triangles);
    EXPECT_TRUE(r.rig.neutral.hasUvs());
    EXPECT_LT((r.rig.neutral.vertices - m.rig.neutral.vertices).cwiseAbs().maxCoeff(), 1e-6);
    for (int i = 0; i < 2; ++i) {
        const double scale = m.rig.deltas[i].cwiseAbs().maxCoeff();
        EXPECT_LE((r.rig.deltas[i] - m.rig.deltas[i]).cwiseAbs().maxCoeff(), scale / 32767.0 + 1e-7);
    }
    EXPECT_LE((r.identityModes[0] - m.identityModes[0]).cwiseAbs().maxCoeff(), 0.1 / 32767.0 * 2);
    std::filesystem::remove_all(dir);
}

TEST(FaceModelFile, RefusesTruncatedAlteredAndForeignFiles) {
    const auto dir = test::tempDir("wfm_bad");
    writeFaceModel((dir / "m.wfm").string(), tinyModel());
    const std::string good = readAll((dir / "m.wfm").string());
    ASSERT_NO_THROW(parseFaceModel(good, "x.wfm"));
    expectRefused(good.substr(0, good.size() - 1), "truncated");
    expectRefused(good.substr(0, 40), "truncated");
    expectRefused(good + "x", "trailing");
    std::string flipped = good;
    flipped[good.size() / 2 + 40] ^= 0x10;
    expectRefused(flipped, "checksum");
    std::string magic = good;
    magic[0] = 'X';
    expectRefused(magic, "magic");
    std::string counts = good;
    counts[12] = char(0x7f);  // vertex count: the payload no longer matches
    expectRefused(counts, "face model");
    EXPECT_THROW(readFaceModel((dir / "missing.wfm").string()), IoError);
    std::filesystem::remove_all(dir);
}

TEST(DefaultData, TheRepositoryShipsTheIctFaceAndTheExemplars) {
    const FaceModel m = loadDefaultFaceModel();
    EXPECT_EQ(m.numVertices(), 9409);
    EXPECT_EQ(m.rig.landmarkVertices.size(), 68u);
    EXPECT_EQ(m.numIdentityModes(), 10);
    EXPECT_GE(m.rig.numShapes(), 53);
    EXPECT_TRUE(m.rig.neutral.hasUvs());
    EXPECT_EQ(m.rig.neutral.units, "cm");
    EXPECT_TRUE(std::filesystem::is_regular_file(findDefaultData(kDefaultExemplarsDir) + "/manifest.json"));
    EXPECT_THROW(findDefaultData("no_such_file.bin"), IoError);
}

TEST(FaceFit, RecoversAProjectedPerson) {
    const FaceModel model = loadDefaultFaceModel();
    std::mt19937 rng(3);
    std::normal_distribution<double> n01;
    Eigen::VectorXd id(model.numIdentityModes());
    for (int k = 0; k < id.size(); ++k) id[k] = n01(rng);
    Eigen::VectorXd expr = Eigen::VectorXd::Zero(model.rig.numShapes());
    const int smile = model.rig.find("mouthSmile_L");
    ASSERT_GE(smile, 0);
    expr[smile] = 0.6;
    const Eigen::MatrixX3d truth = model.shape(id, expr);
    Camera cam;
    cam.intrinsics.width = 640;
    cam.intrinsics.height = 800;
    cam.intrinsics.fx = cam.intrinsics.fy = 1100;
    cam.intrinsics.cx = 319.5;
    cam.intrinsics.cy = 399.5;
    cam.worldToCamera = Pose::Identity();
    cam.worldToCamera.linear() = (Eigen::Vector3d(1, -1, -1).asDiagonal() *
                                  Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix());
    cam.worldToCamera.translation() = Eigen::Vector3d(0.0, 0.0, 0.6);
    // the vertices the fit matches photo landmarks to
    const std::vector<int>& lmv = model.detectorLandmarkVertices.empty() ? model.rig.landmarkVertices : model.detectorLandmarkVertices;
    const FaceLandmarks lm = projectMeshLandmarks(truth * 0.01, lmv, cam);
    ASSERT_TRUE(lm.found());
    FaceFitOptions o;
    o.contour = false;  // exact vertex landmarks: no silhouette to match
    o.focalPx = 1100;
    o.landmarkSigma = 0.003;  // exact landmarks: the data outweighs the priors
    o.identitySigma = 1.0;
    o.expressionSigma = 0.35;
    const FaceFit fit = fitFaceModel(model, lm, cv::Size(640, 800), o);
    EXPECT_LT(fit.rmsPx, 1.0);
    EXPECT_LT(fit.rmsPx, fit.initialRmsPx);
    const double eFit = 10 * alignedMeanVertexError(fit.mesh.vertices, truth);
    const double eMean = 10 * alignedMeanVertexError(model.rig.neutral.vertices, truth);
    EXPECT_LT(eFit, 0.7 * eMean) << "fit " << eFit << " mm, mean face " << eMean << " mm";
    EXPECT_GE(fit.expression.minCoeff(), 0.0);
    EXPECT_LE(fit.expression.maxCoeff(), 1.0);
    EXPECT_THROW(fitFaceModel(model, FaceLandmarks{}, cv::Size(640, 800)), InvalidInputError);
}

namespace {

/// The calibration's renders: 720x900, f = 1300, the head 0.6 m away, frontal (maxYawDeg 0).
Camera calibrationCamera(const Rig& rig) {
    Camera cam;
    cam.intrinsics.width = 720;
    cam.intrinsics.height = 900;
    cam.intrinsics.fx = cam.intrinsics.fy = 1300;
    cam.intrinsics.cx = 359.5;
    cam.intrinsics.cy = 449.5;
    cam.worldToCamera = frontalHeadPose(rig, 0.6);
    return cam;
}

/// Returns the given landmark sets in turn (a detector whose answers the test chooses).
class ScriptedDetector : public LandmarkDetector {
public:
    explicit ScriptedDetector(std::vector<FaceLandmarks> answers) : answers_(std::move(answers)) {}
    FaceLandmarks detect(const cv::Mat&) override { return answers_[calls_++ % answers_.size()]; }

private:
    std::vector<FaceLandmarks> answers_;
    size_t calls_ = 0;
};

/// Answers one landmark set and keeps the images it was shown (what the calibration rendered).
class RecordingDetector : public LandmarkDetector {
public:
    explicit RecordingDetector(FaceLandmarks answer) : answer_(std::move(answer)) {}
    FaceLandmarks detect(const cv::Mat& image) override {
        images.push_back(image.clone());
        return answer_;
    }
    std::vector<cv::Mat> images;

private:
    FaceLandmarks answer_;
};

}  // namespace

TEST(FaceFit, LandmarkCalibrationCanShowTheDetectorPhotoLookRenders) {
    // photoLook: the detector sees the re-shaded render (painted brows and lips, a textured
    // grey background), not the plain one (a flat dark background, no brows to see)
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    const FaceLandmarks base =
        projectMeshLandmarks(model.rig.neutral.vertices * (mm / 1000), model.rig.landmarkVertices, calibrationCamera(model.rig));
    ASSERT_TRUE(base.found());
    RecordingDetector plain(base), photo(base);
    LandmarkCalibrationOptions o;
    o.renders = 1;
    o.maxYawDeg = 0;
    calibrateDetectorLandmarks(model, plain, o);
    o.photoLook = true;
    const LandmarkCalibration cal = calibrateDetectorLandmarks(model, photo, o);
    ASSERT_EQ(plain.images.size(), 1u);
    ASSERT_EQ(photo.images.size(), 1u);
    EXPECT_EQ(cal.rendersUsed, 1);
    const cv::Rect corner(0, 0, 60, 60);  // background in both
    cv::Scalar plainMean, plainStd, photoMean, photoStd;
    cv::meanStdDev(plain.images[0](corner), plainMean, plainStd);
    cv::meanStdDev(photo.images[0](corner), photoMean, photoStd);
    EXPECT_GT(photoMean[1], plainMean[1] + 40) << "the photo look's background is grey";
    // the face itself differs too (albedo, lights, gamma)
    const cv::Point2f nose = base.points[30];
    const cv::Rect face(int(nose.x) - 40, int(nose.y) - 40, 80, 80);
    EXPECT_GT(cv::norm(plain.images[0](face), photo.images[0](face), cv::NORM_L1) / (80.0 * 80 * 3), 5.0);
}

TEST(FaceFit, LandmarkCalibrationKeepsDetectorVerticesOnTheSeenSkin) {
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    const Camera cam = calibrationCamera(model.rig);
    const FaceLandmarks base = projectMeshLandmarks(model.rig.neutral.vertices * (mm / 1000), model.rig.landmarkVertices, cam);
    ASSERT_TRUE(base.found());
    // landmark 62 (upper inner lip) alternates between the upper and the lower lip's outer
    // midpoints (51, 57), whose average lies inside the mouth; landmark 30 (nose tip) slips
    // once onto the forehead (an outlier 4 cm away)
    std::vector<FaceLandmarks> answers(4, base);
    for (int r = 0; r < 4; ++r) answers[size_t(r)].points[62] = base.points[r % 2 ? 57 : 51];
    answers[3].points[30] = cv::Point2f(base.points[30].x, base.points[30].y - 220);
    ScriptedDetector detector(answers);
    LandmarkCalibrationOptions o;
    o.renders = 4;
    o.maxYawDeg = 0;
    const LandmarkCalibration cal = calibrateDetectorLandmarks(model, detector, o);
    ASSERT_EQ(cal.rendersUsed, 4);
    ASSERT_EQ(cal.vertices.size(), 68u);
    ASSERT_EQ(cal.spreadMm.size(), 68u);
    const Eigen::MatrixX3d& V = model.rig.neutral.vertices;
    auto dist = [&](int a, int b) { return mm * (V.row(a) - V.row(b)).norm(); };
    // the lip landmark takes a vertex of the lips, not of the mouth's inner wall
    const int lip = cal.vertices[62];
    EXPECT_LT(std::min(dist(lip, model.rig.landmarkVertices[51]), dist(lip, model.rig.landmarkVertices[57])), 6.0)
        << "vertex " << lip;
    EXPECT_GT(model.rig.neutral.normals(lip, 2), 0.0) << "the lip landmark's vertex faces away from the camera";
    // the nose tip ignores the outlier (identities differ: a few mm)
    EXPECT_LT(dist(cal.vertices[30], model.rig.landmarkVertices[30]), 4.0);
    EXPECT_LT(cal.spreadMm[30], 4.0);
    // jaw landmarks keep the model's vertices
    for (int i = 0; i < 17; ++i) EXPECT_EQ(cal.vertices[size_t(i)], model.rig.landmarkVertices[size_t(i)]);
}

TEST(FaceFit, JawLandmarksKeepTheirVerticesWhereNoContourIsNearer) {
    // a near-frontal person with exact landmarks: the chin's neighbours lie on no occluding
    // contour, so the contour step must not move them to a contour centimetres away
    const FaceModel model = loadDefaultFaceModel();
    std::mt19937 rng(5);
    std::normal_distribution<double> n01;
    Eigen::VectorXd id(model.numIdentityModes());
    for (int k = 0; k < id.size(); ++k) id[k] = n01(rng);
    const Rig person = model.person(id);
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    Camera cam = calibrationCamera(person);
    cam.worldToCamera = frontalHeadPose(person, 0.6, 6.0, -3.0);
    const std::vector<int>& lmv = model.detectorLandmarkVertices.empty() ? model.rig.landmarkVertices : model.detectorLandmarkVertices;
    const FaceLandmarks lm = projectMeshLandmarks(person.neutral.vertices * (mm / 1000), lmv, cam);
    ASSERT_TRUE(lm.found());
    FaceFitOptions o;
    o.focalPx = 1300;
    o.fitFocal = false;
    o.fitExpressions = false;
    const FaceFit fit = fitFaceModel(model, lm, cv::Size(720, 900), o);
    EXPECT_LT(fit.rmsPx, 3.0) << fit.report();
    for (int i = 4; i <= 12; ++i)
        EXPECT_LT(mm * (model.rig.neutral.vertices.row(fit.landmarkVertices[size_t(i)]) -
                        model.rig.neutral.vertices.row(lmv[size_t(i)])).norm(),
                  15.0)
            << "jaw landmark " << i;
    // per-landmark weights: 68 finite values >= 0 or nothing
    o.landmarkWeights.assign(67, 1.0);
    EXPECT_THROW(fitFaceModel(model, lm, cv::Size(720, 900), o), InvalidInputError);
    o.landmarkWeights.assign(68, 1.0);
    o.landmarkWeights[30] = -1;
    EXPECT_THROW(fitFaceModel(model, lm, cv::Size(720, 900), o), InvalidInputError);
    // a zero weight frees a landmark: moved far away, it no longer pulls the fit
    FaceLandmarks moved = lm;
    moved.points[30].y += 60;
    o.landmarkWeights.assign(68, 1.0);
    o.landmarkWeights[30] = 0;
    const FaceFit freed = fitFaceModel(model, moved, cv::Size(720, 900), o);
    EXPECT_LT(freed.rmsInnerPx, 60.0 / std::sqrt(51.0) + 2.0) << freed.report();
    EXPECT_LT(mm * alignedMeanVertexError(freed.mesh.vertices, fit.mesh.vertices), 0.5);
    // the mirror spread as that landmark's noise: where dlib's two runs disagree by 60 px the
    // moved landmark pulls the face less than at the nominal noise (PerLandmark), and the
    // landmarks' spread is ignored unless asked for
    o.landmarkWeights.clear();
    const FaceFit pulled = fitFaceModel(model, moved, cv::Size(720, 900), o);
    moved.mirrorSpread.assign(68, 0.0f);
    moved.mirrorSpread[30] = 60.0f;
    const FaceFit ignored = fitFaceModel(model, moved, cv::Size(720, 900), o);
    EXPECT_LT(mm * alignedMeanVertexError(ignored.mesh.vertices, pulled.mesh.vertices), 1e-9);
    o.mirrorSpreadWeighting = MirrorSpreadWeighting::PerLandmark;
    const FaceFit weighted = fitFaceModel(model, moved, cv::Size(720, 900), o);
    EXPECT_LT(alignedMeanVertexError(weighted.mesh.vertices, fit.mesh.vertices),
              0.7 * alignedMeanVertexError(pulled.mesh.vertices, fit.mesh.vertices));
    // PerImageAllTerms: the pooled spread scales the landmark sigma itself, the same fit as a
    // landmarkSigma larger by sqrt(1 + mean d^2 / (8 sigma^2))
    FaceLandmarks uniform = lm;
    const double sigmaPx = o.landmarkSigma * lm.faceWidth();
    uniform.mirrorSpread.assign(68, float(std::sqrt(8.0 * 3.0) * sigmaPx));  // noise 2 sigma
    o.mirrorSpreadWeighting = MirrorSpreadWeighting::PerImageAllTerms;
    const FaceFit pooled = fitFaceModel(model, uniform, cv::Size(720, 900), o);
    o.mirrorSpreadWeighting = MirrorSpreadWeighting::Off;
    o.landmarkSigma *= 2.0;
    const FaceFit wider = fitFaceModel(model, uniform, cv::Size(720, 900), o);
    EXPECT_LT(mm * alignedMeanVertexError(pooled.mesh.vertices, wider.mesh.vertices), 1e-3);
}

TEST(FaceFit, MirrorSpreadWeightsAddTheSpreadToTheNominalNoise) {
    // sigma_i^2 = sigma^2 + d_i^2 / 8, weight sigma / sigma_i
    std::vector<float> d(68, 0.0f);
    d[10] = float(std::sqrt(8.0) * 2.0);  // sigma_i^2 = 2 sigma^2 at sigma 2 px
    d[40] = float(std::sqrt(8.0 * 3.0) * 2.0);  // 4 sigma^2
    const std::vector<double> w = mirrorSpreadWeights(d, 2.0, MirrorSpreadWeighting::PerLandmark);
    ASSERT_EQ(w.size(), 68u);
    EXPECT_NEAR(w[10], 1.0 / std::sqrt(2.0), 1e-6);
    EXPECT_NEAR(w[40], 0.5, 1e-6);
    EXPECT_DOUBLE_EQ(w[0], 1.0);
    // pooled: one weight from the mean of the squared spreads, (8 + 24) * 4 / 68 / 8 sigma^2 extra
    const std::vector<double> p = mirrorSpreadWeights(d, 2.0, MirrorSpreadWeighting::PerImage);
    const double expected = 1.0 / std::sqrt(1.0 + (1.0 + 3.0) / 68.0);
    for (double v : p) EXPECT_NEAR(v, expected, 1e-6);
    for (double v : mirrorSpreadWeights(d, 2.0, MirrorSpreadWeighting::Off)) EXPECT_DOUBLE_EQ(v, 1.0);
    for (double v : mirrorSpreadWeights(d, 2.0, MirrorSpreadWeighting::PerImageAllTerms)) EXPECT_DOUBLE_EQ(v, 1.0);
    EXPECT_THROW(mirrorSpreadWeights(std::vector<float>(67, 0.0f), 2.0, MirrorSpreadWeighting::PerLandmark), InvalidInputError);
    d[3] = -1.0f;
    EXPECT_THROW(mirrorSpreadWeights(d, 2.0, MirrorSpreadWeighting::PerLandmark), InvalidInputError);
    d[3] = 0.0f;
    EXPECT_THROW(mirrorSpreadWeights(d, 0.0, MirrorSpreadWeighting::PerLandmark), InvalidInputError);
}

/// The height-from-shading tests' scene: a fronto-parallel plane 0.5 m away at f = 2000 px
/// (0.25 mm per pixel), normal (0, 0, -1) toward the camera.
struct PlaneView {
    int W = 160, H = 120;
    double pitch = 1000.0 * 0.5 / 2000;  // mm per pixel
    Intrinsics k;
    cv::Mat depth, normals;
    PlaneView() {
        k.width = W;
        k.height = H;
        k.fx = k.fy = 2000;
        k.cx = (W - 1) / 2.0;
        k.cy = (H - 1) / 2.0;
        depth = cv::Mat(H, W, CV_32F, cv::Scalar(0.5));
        normals = cv::Mat(H, W, CV_32FC3, cv::Scalar(0, 0, -1));
    }
    /// Parallel furrows across the rows: -depthMm exp(-8 sin^2((y + shiftPx) pitch / 2.5)) by
    /// default (a 0.5 mm furrow every 2.5 pi mm); `sharpness` narrows them.
    cv::Mat furrows(double depthMm = 0.5, double shiftPx = 0, double sharpness = 8) const {
        cv::Mat h(H, W, CV_32F);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x)
                h.at<float>(y, x) = float(-depthMm * std::exp(-std::pow(std::sin((y + shiftPx) * pitch / 2.5), 2) * sharpness));
        return h;
    }
    /// Lambertian photo (albedo 0.6) of `heightMm` on the plane under `light`; `textured`
    /// multiplies a fine +-3 % pattern (pores, albedo) that the height does not explain.
    cv::Mat shade(const cv::Mat& heightMm, const Light& light, bool textured = false) const {
        cv::Mat image(H, W, CV_32F);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                auto h = [&](int xx, int yy) {
                    return double(heightMm.at<float>(std::clamp(yy, 0, H - 1), std::clamp(xx, 0, W - 1)));
                };
                const double hx = (h(x + 1, y) - h(x - 1, y)) / (2 * pitch), hy = (h(x, y + 1) - h(x, y - 1)) / (2 * pitch);
                // the height grows toward the camera (-z) from a plane facing it: n' ~ (-hx, -hy, -1)
                const Eigen::Vector3d n = Eigen::Vector3d(-hx, -hy, -1).normalized();
                const double texture = textured ? 1.0 + 0.03 * std::sin(1.7 * x + 0.3 * y) * std::cos(2.3 * y - 0.7 * x) : 1.0;
                image.at<float>(y, x) =
                    float(texture * 0.6 * (light.ambient + (1 - light.ambient) * std::max(0.0, n.dot(light.direction))));
            }
        return image;
    }
};

TEST(HeightFromShading, MeasuresTheScaleOfAFurrowFromItsShading) {
    // a fronto-parallel plane 0.5 m away, 0.25 mm per pixel, a furrow field lit from above
    const PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    const Intrinsics& k = v.k;
    const cv::Mat &depth = v.depth, &normals = v.normals;
    const cv::Mat truth = v.furrows();
    cv::Mat image(H, W, CV_32F);
    Light light;
    light.direction = Eigen::Vector3d(0.2, -0.8, -0.6).normalized();  // camera frame: from above, toward the camera
    light.ambient = 0.3;
    image = v.shade(truth, light);
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    const cv::Mat shallow = truth * 0.3;
    const ShadingScale s = heightScaleFromShading(image, shallow, mask, depth, normals, k, light, pitch);
    ASSERT_TRUE(s.estimated) << s.report();
    EXPECT_GT(s.correlation, 0.9) << s.report();
    EXPECT_NEAR(s.scale, 1 / 0.3, 0.15 / 0.3) << s.report();
    EXPECT_FALSE(s.bounded) << s.report();
    EXPECT_DOUBLE_EQ(s.unbounded, s.scale);
    // a bound below the fit: the scale is the bound, flagged as not a measurement, the fit's own value kept
    ShadingScaleOptions capped;
    capped.maxScale = 2.0;
    const ShadingScale c = heightScaleFromShading(image, shallow, mask, depth, normals, k, light, pitch, capped);
    ASSERT_TRUE(c.estimated) << c.report();
    EXPECT_TRUE(c.bounded) << c.report();
    EXPECT_DOUBLE_EQ(c.scale, 2.0);
    EXPECT_NEAR(c.unbounded, s.scale, 0.02 * s.scale) << c.report();
    EXPECT_NE(c.report().find("bound"), std::string::npos) << c.report();
    EXPECT_FALSE(c.depthBound);
    // a depth bound: the furrows (0.15 mm deep in `shallow`) may be at most 0.3 mm deep -> scale <= 2
    ShadingScaleOptions deep;
    deep.maxDepthMm = 0.3;
    const ShadingScale d = heightScaleFromShading(image, shallow, mask, depth, normals, k, light, pitch, deep);
    EXPECT_TRUE(d.bounded && d.depthBound) << d.report();
    EXPECT_NEAR(d.scale, 2.0, 0.02) << d.report();
    EXPECT_NE(d.report().find("maxDepthMm"), std::string::npos) << d.report();
    deep.maxDepthMm = 3.0;  // a bound the fit does not reach: a measurement
    const ShadingScale d3 = heightScaleFromShading(image, shallow, mask, depth, normals, k, light, pitch, deep);
    EXPECT_FALSE(d3.bounded) << d3.report();
    EXPECT_NEAR(d3.scale, s.scale, 1e-6);
    deep.maxDepthMm = -1;
    EXPECT_THROW(heightScaleFromShading(image, shallow, mask, depth, normals, k, light, pitch, deep), InvalidInputError);
    // no relation between height and photo: no estimate
    const ShadingScale flat = heightScaleFromShading(cv::Mat(H, W, CV_32F, cv::Scalar(0.5)), shallow, mask, depth,
                                                     normals, k, light, pitch);
    EXPECT_FALSE(flat.estimated);
    EXPECT_DOUBLE_EQ(flat.scale, 1.0);
    EXPECT_THROW(heightScaleFromShading(image, shallow, cv::Mat(), depth, normals, k, light, pitch), InvalidInputError);
}

TEST(HeightFromShading, GivesScaleOneOnTheTrueHeightUnderANearFrontalLight) {
    // deep narrow furrows (1 mm, walls up to ~0.8 mm/mm) under the face lab's near-frontal light:
    // the shading is far from linear in the gradient (a furrow darkens both its walls), and the
    // photo has a fine texture that the height does not explain. The true height must come out
    // at scale ~1, half of it at ~2.
    const PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    const Intrinsics& k = v.k;
    const cv::Mat &depth = v.depth, &normals = v.normals;
    cv::Mat truth(H, W, CV_32F), image(H, W, CV_32F);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double d = std::fmod(y * pitch + 0.3 * x * pitch, 6.0) - 3.0;  // oblique furrows 6 mm apart
            truth.at<float>(y, x) = float(-1.0 * std::exp(-d * d / (2 * 0.7 * 0.7)));
        }
    Light light;
    light.direction = Eigen::Vector3d(-0.35, -0.45, -1.0).normalized();
    light.ambient = 0.3;
    image = v.shade(truth, light, true);
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    const ShadingScale s = heightScaleFromShading(image, truth, mask, depth, normals, k, light, pitch);
    ASSERT_TRUE(s.estimated) << s.report();
    EXPECT_NEAR(s.scale, 1.0, 0.12) << s.report();
    const cv::Mat half = truth * 0.5;
    const ShadingScale s2 = heightScaleFromShading(image, half, mask, depth, normals, k, light, pitch);
    EXPECT_NEAR(s2.scale / s.scale, 2.0, 0.1) << s2.report() << " truth: " << s.report();
    // the first-order shading misses the walls' common darkening: it explains the photo less
    ShadingScaleOptions linear;
    linear.nonlinear = false;
    const ShadingScale sl = heightScaleFromShading(image, truth, mask, depth, normals, k, light, pitch, linear);
    EXPECT_LT(sl.correlation, s.correlation - 0.05) << sl.report() << " vs " << s.report();
    // the texture the height does not explain inflates equal standard deviations, not the fit
    ShadingScaleOptions std;
    std.contrast = ShadingContrast::Std;
    const ShadingScale ss = heightScaleFromShading(image, truth, mask, depth, normals, k, light, pitch, std);
    EXPECT_GT(ss.scale, s.scale) << ss.report() << " vs " << s.report();
}

TEST(HeightFromShading, DividesOutTheMeshShadingBeforeComparing) {
    // the plane's normals bent like a bumpy face (+-0.5 rad every ~19 mm, inside the high-pass's
    // reach), furrows on top: the photo's contrast holds the bumps' own shading, which the
    // height does not explain unless the mesh's unwrinkled shading is divided out first
    PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double t = 0.5 * std::sin(x * pitch / 3.0);
            v.normals.at<cv::Vec3f>(y, x) = cv::Vec3f(float(std::sin(t)), 0.0f, float(-std::cos(t)));
        }
    Light light;
    light.direction = Eigen::Vector3d(-0.35, -0.45, -1.0).normalized();
    light.ambient = 0.3;
    const cv::Mat truth = v.furrows();
    cv::Mat image(H, W, CV_32F);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            auto h = [&](int xx, int yy) { return double(truth.at<float>(std::clamp(yy, 0, H - 1), std::clamp(xx, 0, W - 1))); };
            const double hx = (h(x + 1, y) - h(x - 1, y)) / (2 * pitch), hy = (h(x, y + 1) - h(x, y - 1)) / (2 * pitch);
            const cv::Vec3f nv = v.normals.at<cv::Vec3f>(y, x);
            const Eigen::Vector3d n = (Eigen::Vector3d(nv[0], nv[1], nv[2]) - Eigen::Vector3d(hx, hy, 0)).normalized();
            image.at<float>(y, x) = float(0.6 * (light.ambient + (1 - light.ambient) * std::max(0.0, n.dot(light.direction))));
        }
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    const ShadingScale on = heightScaleFromShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch);
    ShadingScaleOptions plain;
    plain.meshShading = false;
    const ShadingScale off = heightScaleFromShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, plain);
    ASSERT_TRUE(on.estimated) << on.report();
    EXPECT_GT(on.correlation, off.correlation + 0.1) << on.report() << " vs " << off.report();
    EXPECT_NEAR(on.scale, 1.0, 0.15) << on.report();
}

TEST(HeightFromShading, ShadeDetailCountsTheKeptFineBandInTheShading) {
    // the synthesized height is the true one: its fine band (kept) already explains part of the
    // shading; fitting the coarse band to the whole shading counts that part twice unless the
    // fine band tilts the normal in the residual too (shadeDetail)
    const PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    const cv::Mat truth = v.furrows();
    Light light;
    light.direction = Eigen::Vector3d(0.2, -0.8, -0.6).normalized();
    light.ambient = 0.3;
    const cv::Mat image = v.shade(truth, light);
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    const cv::Rect inner(30, 30, W - 60, H - 60);
    auto rmsError = [&](const cv::Mat& a) { return cv::norm(a(inner) - truth(inner)) / std::sqrt(double(inner.area())); };
    ShadingFitOptions o;
    o.detailMm = 0.5;
    const cv::Mat twice = fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o);
    o.shadeDetail = true;
    const cv::Mat once = fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o);
    EXPECT_LT(rmsError(once), 0.6 * rmsError(twice)) << rmsError(once) << " vs " << rmsError(twice);
    EXPECT_LT(rmsError(once), 0.05) << rmsError(once) << " vs " << rmsError(twice);
}

TEST(HeightFromShading, FitsTheCoarseHeightToTheShadingAndKeepsTheFineBand) {
    // the plane and furrows of the test above; the synthesized height has the wrong furrows
    const PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    const Intrinsics& k = v.k;
    const cv::Mat &depth = v.depth, &normals = v.normals;
    const cv::Mat truth = v.furrows(), wrong = v.furrows(0.2, 9);
    cv::Mat image(H, W, CV_32F);
    Light light;
    light.direction = Eigen::Vector3d(0.2, -0.8, -0.6).normalized();
    light.ambient = 0.3;
    image = v.shade(truth, light);
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    const cv::Rect inner(30, 30, W - 60, H - 60);
    auto corr = [&](const cv::Mat& a, const cv::Mat& b = cv::Mat()) {
        const cv::Mat t = b.empty() ? truth : b;
        cv::Mat ma, sa, mb, sb, ab;
        cv::meanStdDev(a(inner), ma, sa);
        cv::meanStdDev(t(inner), mb, sb);
        cv::multiply(a(inner) - ma.at<double>(0), t(inner) - mb.at<double>(0), ab);
        return cv::mean(ab)[0] / (sa.at<double>(0) * sb.at<double>(0));
    };
    ShadingFitOptions o;
    o.detailMm = 0.1;  // the wrong height's whole band is coarse: the shading replaces it
    const cv::Mat fitted = fitHeightToShading(image, wrong, mask, depth, normals, k, light, pitch, o);
    EXPECT_LT(corr(wrong), 0.0);
    EXPECT_GT(corr(fitted), 0.8);
    // off the mask the synthesized height is kept
    EXPECT_EQ(fitted.at<float>(5, 5), wrong.at<float>(5, 5));
    // inside, the result stays within clampRange times the input's range (the true furrows are
    // 2.5x the wrong ones: clamped at 1.5x, or deeper without the clamp)
    double lo, hi;
    cv::minMaxLoc(fitted(inner), &lo, &hi);
    EXPECT_GE(lo, -0.2 * o.clampRange - 1e-4);
    {
        ShadingFitOptions free = o;
        free.clampRange = 0;
        const cv::Mat unclamped = fitHeightToShading(image, wrong, mask, depth, normals, k, light, pitch, free);
        double lo2, hi2;
        cv::minMaxLoc(unclamped(inner), &lo2, &hi2);
        EXPECT_LT(lo2, lo - 0.05);
    }
    // without the shading term the synthesized shape stays (smoothed)
    o.shadingWeight = 0;
    o.gaussNewtonSteps = 1;  // linear then
    const cv::Mat kept = fitHeightToShading(image, wrong, mask, depth, normals, k, light, pitch, o);
    EXPECT_LT(corr(kept), 0.0);
    EXPECT_GT(corr(kept, wrong), 0.8);
    EXPECT_THROW(fitHeightToShading(image, wrong, cv::Mat(), depth, normals, k, light, pitch), InvalidInputError);
}

TEST(HeightFromShading, HighlightSoftnessLetsThePriorLeadWhereAHighlightWasRemoved) {
    // the synthesized height is the truth; the photo's shading is the truth's except in a disk where a
    // highlight was taken out badly (30 % too bright left over). The specular map marks the disk: with
    // highlightSoftness the fit there follows the prior (the truth) instead of the spoiled shading
    const PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    const cv::Mat truth = v.furrows();
    Light light;
    light.direction = Eigen::Vector3d(0.2, -0.8, -0.6).normalized();
    light.ambient = 0.3;
    cv::Mat image = v.shade(truth, light);
    cv::Mat disk = cv::Mat::zeros(H, W, CV_8U), specular(H, W, CV_32F, cv::Scalar(0));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            if ((x - W / 2) * (x - W / 2) + (y - H / 2) * (y - H / 2) <= 12 * 12) disk.at<uchar>(y, x) = 255;
    cv::Mat bright = image * 1.3;
    bright.copyTo(image, disk);
    specular.setTo(cv::Scalar(0.3), disk);
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    auto rmsIn = [&](const cv::Mat& a, const cv::Mat& m) {
        cv::Mat d = a - truth, d2;
        cv::multiply(d, d, d2);
        return std::sqrt(cv::mean(d2, m)[0]);
    };
    ShadingFitOptions o;
    o.detailMm = 0.1;
    o.highlightSoftness = 0;
    const cv::Mat off = fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o, specular);
    o.highlightSoftness = 0.05;
    const cv::Mat on = fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o, specular);
    EXPECT_GT(rmsIn(off, disk), 0.02) << rmsIn(off, disk);
    std::printf("highlight disk RMS error: %.4f mm off, %.4f mm on\n", rmsIn(off, disk), rmsIn(on, disk));
    EXPECT_LT(rmsIn(on, disk), 0.5 * rmsIn(off, disk)) << rmsIn(on, disk) << " vs " << rmsIn(off, disk);
    // without a map the option does nothing
    const cv::Mat noMap = fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o);
    EXPECT_EQ(cv::norm(noMap, off, cv::NORM_INF), 0.0);
    EXPECT_THROW(fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o, cv::Mat(4, 4, CV_32F)),
                 InvalidInputError);
}

TEST(HeightFromShading, RidgeWeightKeepsTheFitFromInventingRidges) {
    // furrows only (h <= 0) in the photo; the synthesized start has narrow furrows on the upper
    // walls of the true ones: the shading fit makes ridges of the lower walls, fewer when ridges
    // cost (ridgeWeight), while from the furrow-only truth the penalty changes little
    const PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    const cv::Mat truth = v.furrows(), wrong = v.furrows(0.3, -5, 30);
    Light light;
    light.direction = Eigen::Vector3d(0.2, -0.8, -0.6).normalized();
    light.ambient = 0.3;
    const cv::Mat image = v.shade(truth, light);
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    const cv::Rect inner(30, 30, W - 60, H - 60);
    auto ridge = [&](const cv::Mat& a) { return cv::norm(cv::max(a(inner), 0.0f)) / std::sqrt(double(inner.area())); };
    auto rmsError = [&](const cv::Mat& a) { return cv::norm(a(inner) - truth(inner)) / std::sqrt(double(inner.area())); };
    ShadingFitOptions o;
    o.clampRange = 0;
    o.ridgeWeight = 0;
    const cv::Mat free = fitHeightToShading(image, wrong, mask, v.depth, v.normals, v.k, light, pitch, o);
    o.ridgeWeight = ShadingFitOptions{}.ridgeWeight;
    ASSERT_GT(o.ridgeWeight, 0.0);
    const cv::Mat penalized = fitHeightToShading(image, wrong, mask, v.depth, v.normals, v.k, light, pitch, o);
    // (this plane's fit is near the truth already: the penalty trims ridges at about the same error;
    // on the face lab it lifts the correlation, depth_scale_bench)
    EXPECT_LT(ridge(penalized), 0.8 * ridge(free)) << ridge(penalized) << " vs " << ridge(free);
    EXPECT_LT(rmsError(penalized), 1.1 * rmsError(free)) << rmsError(penalized) << " vs " << rmsError(free);
    // furrows are free: from the true (furrow-only) height the penalty changes little
    const cv::Mat fromTruth = fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o);
    o.ridgeWeight = 0;
    const cv::Mat fromTruthFree = fitHeightToShading(image, truth, mask, v.depth, v.normals, v.k, light, pitch, o);
    EXPECT_LT(cv::norm(fromTruth(inner) - fromTruthFree(inner)) / std::sqrt(double(inner.area())), 0.05);  // of 0.5 mm furrows
    o.ridgeWeight = -1;
    EXPECT_THROW(fitHeightToShading(image, wrong, mask, v.depth, v.normals, v.k, light, pitch, o), InvalidInputError);
}

TEST(HeightFromShading, AlongWeightKeepsAFurrowALineThroughAlbedoSpots) {
    // straight furrows along x (depth constant along them) seen through albedo spots (+-10 %,
    // ~3 mm) that the shading fit reads as depth; the synthesized start is the furrows broken
    // into dashes. Penalizing the height's change along the photo's line direction keeps each
    // furrow's depth even along its length (and nearer the truth); across the lines it costs nothing.
    const PlaneView v;
    const int W = v.W, H = v.H;
    const double pitch = v.pitch;
    cv::Mat truth(H, W, CV_32F), dashed(H, W, CV_32F);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float f = float(-0.5 * std::exp(-std::pow(std::sin(y * pitch / 2.5), 2) * 8));
            truth.at<float>(y, x) = f;
            dashed.at<float>(y, x) = f * float(0.5 + 0.5 * std::cos(2 * M_PI * x * pitch / 6.0));
        }
    Light light;
    light.direction = Eigen::Vector3d(0.2, -0.8, -0.6).normalized();
    light.ambient = 0.3;
    cv::Mat image = v.shade(truth, light);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            image.at<float>(y, x) *= float(1.0 + 0.1 * std::sin(x * pitch / 1.1 + 0.4 * y * pitch) * std::cos(y * pitch / 1.3));
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    mask(cv::Rect(10, 10, W - 20, H - 20)).setTo(255);
    const cv::Rect inner(30, 30, W - 60, H - 60);
    // the spread along x of each row's height (mean over rows, weighted by the true depth there)
    auto alongSpread = [&](const cv::Mat& a) {
        double s = 0, w = 0;
        for (int y = inner.y; y < inner.y + inner.height; ++y) {
            cv::Mat m, sd;
            cv::meanStdDev(a(cv::Rect(inner.x, y, inner.width, 1)), m, sd);
            const double d = -truth.at<float>(y, inner.x);
            s += d * sd.at<double>(0);
            w += d;
        }
        return s / w;
    };
    auto rmsError = [&](const cv::Mat& a) { return cv::norm(a(inner) - truth(inner)) / std::sqrt(double(inner.area())); };
    ShadingFitOptions o;
    o.clampRange = 0;
    o.alongWeight = 0;
    const cv::Mat free = fitHeightToShading(image, dashed, mask, v.depth, v.normals, v.k, light, pitch, o);
    o.alongWeight = 100;
    const cv::Mat lined = fitHeightToShading(image, dashed, mask, v.depth, v.normals, v.k, light, pitch, o);
    EXPECT_LT(alongSpread(lined), 0.5 * alongSpread(free)) << alongSpread(lined) << " vs " << alongSpread(free);
    EXPECT_LT(rmsError(lined), 0.7 * rmsError(free)) << rmsError(lined) << " vs " << rmsError(free);
    // where the start is already the truth and the photo clean, the term costs nothing (the fit
    // without it moves off the truth too: shadeDetail is off)
    const cv::Mat clean = v.shade(truth, light);
    const cv::Mat fromTruth = fitHeightToShading(clean, truth, mask, v.depth, v.normals, v.k, light, pitch, o);
    ShadingFitOptions plain = o;
    plain.alongWeight = 0;
    const cv::Mat fromTruthPlain = fitHeightToShading(clean, truth, mask, v.depth, v.normals, v.k, light, pitch, plain);
    EXPECT_LE(rmsError(fromTruth), rmsError(fromTruthPlain) * 1.02) << rmsError(fromTruth) << " vs " << rmsError(fromTruthPlain);
    o.alongWeight = -1;
    EXPECT_THROW(fitHeightToShading(image, dashed, mask, v.depth, v.normals, v.k, light, pitch, o), InvalidInputError);
    o.alongWeight = 1;
    o.alongSigmaMm = 0;
    EXPECT_THROW(fitHeightToShading(image, dashed, mask, v.depth, v.normals, v.k, light, pitch, o), InvalidInputError);
}
