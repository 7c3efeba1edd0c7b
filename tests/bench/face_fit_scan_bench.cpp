// Benchmark of the morphable face fit (model/face_fit.hpp) on data the project did not make:
// the Lee Perry-Smith head scan (../shared/data/leeperrysmith: a real person's geometry and
// skin texture, not an ICT identity), rendered with its colour texture (Lambertian + ambient)
// at a few yaws, then fitted exactly as `wrinkle-synth run` fits a photo (fitFaceToPhoto():
// mirror-averaged dlib landmarks, the FaceFitOptions defaults, the render as the photo). The
// figure is the mean distance (mm) from the fitted face's front-area vertices to the scan's
// surface (closest point on its triangles) after a similarity alignment (ICP with scale),
// beside the generic neutral's (the mean face) under the same alignment.
//
// The scan's scale and pose: the mean ICT face's detector landmark vertices (17-67) are aligned
// by a similarity to the scan points under dlib's landmarks on a frontal render (through the
// render's triangle buffer), refined by ICP of the mean face's front area onto the scan: the
// scan is then in the model's frame and centimetres (so its size is the mean face's by
// construction; the line "scan scale" gives the implied units and inter-ocular distance).
//
// The front area (ICT vertex sets): the mean face's vertices facing forward (normal z > 0.3)
// between the chin landmark (8) and 30 mm above the brows (19, 24), inside the jaw's outer
// landmarks (0, 16) in x: eyes, nose, mouth, cheeks, forehead, chin; no neck, ears or scalp.
//
// Peers (e.g. eos, built outside the repository, see the README's benchmark section) get the
// same landmarks: --dump DIR writes per case NAME.lm (image width height, then 68 "x y"
// lines), NAME.libwrinkle.obj (our fitted face, model frame), NAME.truth.obj (ICT cases: the true
// face), and ict_model.bin (the model the fit uses, see writeModel()). --score-lps MESH.obj and
// --score-ict TRUTH.obj MESH.obj score a mesh of the model's topology as above.
//
// Usage: face_fit_scan_bench [--yaws -20,0,20] [--ict N] [--seed S]... [--dump DIR] [--save]
//        face_fit_scan_bench --score-lps MESH.obj | --score-ict TRUTH.obj MESH.obj
// --ict N: also N face_fit_bench --photo-look cases per --seed (the same renders: the same
// random identities, poses and photo look as face_fit_bench CASES --photo-look --seed S), scored
// as face_fit_bench scores them (aligned mean vertex error over all vertices).
// Skips (exit 0) when ../shared/data (or WRINKLE_DATA_DIR) is absent.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#include <opencv2/imgproc.hpp>

#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/photo_look.hpp"
#include "wrinkle/geometry/closest_point.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/model/face_fit.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/render/renderer.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

std::string dataDir() {  // as tests/test_support.hpp (which needs gtest)
    if (const char* env = std::getenv("WRINKLE_DATA_DIR"); env && *env) return fs::is_directory(env) ? env : "";
    const fs::path p = fs::path(WRINKLE_SOURCE_DIR) / ".." / "shared" / "data";
    return fs::is_directory(p) ? fs::weakly_canonical(p).string() : "";
}

const std::vector<int>& detectorVertices(const FaceModel& m) {
    return m.detectorLandmarkVertices.size() == 68 ? m.detectorLandmarkVertices : m.rig.landmarkVertices;
}

/// The front area of the model (see the file comment), from the mean face.
std::vector<int> frontArea(const FaceModel& m) {
    const Eigen::MatrixX3d& N = m.rig.neutral.vertices;
    const double mm = millimetresPerUnit(m.rig.neutral.units);
    const std::vector<int>& lm = detectorVertices(m);
    const double yChin = N(lm[8], 1), yTop = std::max(N(lm[19], 1), N(lm[24], 1)) + 30.0 / mm;
    const double xLo = std::min(N(lm[0], 0), N(lm[16], 0)), xHi = std::max(N(lm[0], 0), N(lm[16], 0));
    std::vector<int> v;
    for (int i = 0; i < m.numVertices(); ++i)
        if (m.rig.neutral.normals(i, 2) > 0.3 && N(i, 1) >= yChin && N(i, 1) <= yTop && N(i, 0) >= xLo && N(i, 0) <= xHi)
            v.push_back(i);
    return v;
}

Eigen::Matrix3Xd rowsOf(const Eigen::MatrixX3d& V, const std::vector<int>& idx) {
    Eigen::Matrix3Xd P(3, Eigen::Index(idx.size()));
    for (size_t k = 0; k < idx.size(); ++k) P.col(Eigen::Index(k)) = V.row(idx[k]).transpose();
    return P;
}

struct SurfaceScore {
    double meanMm = 0, medianMm = 0, scale = 1;  ///< after the alignment; scale: the alignment's
};

/// ICP with scale of the points `P` (3 x n, model units) onto `scan`, from `start`; the mean
/// and median closest-point distance after it (mm).
SurfaceScore scoreOnSurface(const Eigen::Matrix3Xd& P, const MeshClosestPoint& scan, double mmPerUnit,
                            Eigen::Matrix4d start = Eigen::Matrix4d::Identity(), int iterations = 40) {
    Eigen::Matrix4d T = start;
    std::vector<double> d(size_t(P.cols()));
    for (int it = 0; it <= iterations; ++it) {
        Eigen::Matrix3Xd Q(3, P.cols());
        for (Eigen::Index k = 0; k < P.cols(); ++k) {
            const Eigen::Vector3d p = T.topLeftCorner<3, 3>() * P.col(k) + T.topRightCorner<3, 1>();
            const ClosestPointHit h = scan.query(p);
            Q.col(k) = h.point;
            d[size_t(k)] = h.distance;
        }
        if (it == iterations) break;
        T = Eigen::umeyama(P, Q, true);
    }
    SurfaceScore s;
    for (double x : d) s.meanMm += x;
    s.meanMm = mmPerUnit * s.meanMm / double(d.size());
    std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
    s.medianMm = mmPerUnit * d[d.size() / 2];
    s.scale = std::cbrt(T.topLeftCorner<3, 3>().determinant());
    return s;
}

/// The head pose of face_fit_bench's renders (frontalHeadPose of the mean face: its box centre
/// at `distance` on the axis), so the scan, put in the model's frame, sits where an ICT face would.
Pose scanPose(const FaceModel& m, double distance, double yaw, double pitch = 0) {
    return frontalHeadPose(m.rig, distance, yaw, pitch);
}

Intrinsics benchCamera() {  // face_fit_bench's camera
    Intrinsics k;
    k.width = 720;
    k.height = 900;
    k.fx = k.fy = 1300;
    k.cx = 359.5;
    k.cy = 449.5;
    return k;
}

RenderResult renderScan(const FaceMesh& scan, const cv::Mat& texture, const Pose& pose, double metresPerUnit) {
    Camera cam;
    cam.intrinsics = benchCamera();
    cam.worldToCamera = pose;
    RenderOptions ro;
    ro.metresPerUnit = metresPerUnit;
    ro.albedoTexture = texture;
    ro.specular = 0;  // Lambertian + ambient
    ro.lights = {DirectionalLight{{-0.35, -0.45, -1.0}, 0.7}};
    ro.ambient = 0.35;
    ro.background = cv::Vec3b(96, 104, 112);
    return render(scan, cam, ro);
}

/// The 3-D scan point (scan units) under each landmark of `lm` in render `r`; NaN when off the scan.
std::vector<Eigen::Vector3d> scanPointsUnder(const FaceLandmarks& lm, const RenderResult& r, const FaceMesh& scan) {
    std::vector<Eigen::Vector3d> out;
    for (const cv::Point2f& p : lm.points) {
        const int x = int(std::lround(p.x)), y = int(std::lround(p.y));
        Eigen::Vector3d q = Eigen::Vector3d::Constant(std::nan(""));
        if (x >= 0 && y >= 0 && x < r.triangleId.cols && y < r.triangleId.rows && r.triangleId.at<int>(y, x) >= 0) {
            const int t = r.triangleId.at<int>(y, x);
            const cv::Vec3f b = r.barycentric.at<cv::Vec3f>(y, x);
            q.setZero();
            for (int c = 0; c < 3; ++c) q += double(b[c]) * scan.vertices.row(scan.triangles(t, c)).transpose();
        }
        out.push_back(q);
    }
    return out;
}

/// The scan in the model's frame and units: similarity from dlib's frontal landmarks, then ICP
/// of the mean face's front area. Prints the implied scale. Throws when dlib finds no face.
FaceMesh placeScan(FaceMesh scan, const cv::Mat& texture, const FaceModel& m, DlibLandmarkDetector& dlib,
                   const std::vector<int>& front) {
    const double mmM = millimetresPerUnit(m.rig.neutral.units);
    // start: the scan's box centre on the mean face's, a head breadth of 155 mm (y up, z out: as the model)
    const Eigen::RowVector3d lo = scan.vertices.colwise().minCoeff(), hi = scan.vertices.colwise().maxCoeff();
    const double s0 = (155.0 / mmM) / (hi.x() - lo.x());
    const Eigen::RowVector3d cM = 0.5 * (m.rig.neutral.vertices.colwise().minCoeff() + m.rig.neutral.vertices.colwise().maxCoeff());
    const Eigen::RowVector3d mid(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), hi.z());
    const Eigen::RowVector3d frontM(cM.x(), cM.y(), m.rig.neutral.vertices.col(2).maxCoeff());
    Eigen::MatrixX3d V0 = ((scan.vertices.rowwise() - mid) * s0).rowwise() + frontM;
    double total = s0;
    Eigen::Matrix4d A = Eigen::Matrix4d::Identity();  // scan (model units after s0) -> model frame
    for (int round = 0; round < 2; ++round) {
        FaceMesh placed = scan;
        placed.vertices = V0;
        const RenderResult r = renderScan(placed, texture, scanPose(m, 0.6, 0), mmM / 1000.0);
        const FaceLandmarks lm = dlib.detect(r.rgb);
        if (!lm.found()) throw InvalidInputError("LeePerrySmith frontal render: dlib found no face (" + lm.reason + ")");
        const std::vector<Eigen::Vector3d> q = scanPointsUnder(lm, r, placed);
        std::vector<int> use;
        for (int i = 17; i < 68; ++i)
            if (q[size_t(i)].allFinite()) use.push_back(i);
        Eigen::Matrix3Xd from(3, Eigen::Index(use.size())), to(3, Eigen::Index(use.size()));
        for (size_t k = 0; k < use.size(); ++k) {
            from.col(Eigen::Index(k)) = q[size_t(use[k])];
            to.col(Eigen::Index(k)) = m.rig.neutral.vertices.row(detectorVertices(m)[size_t(use[k])]).transpose();
        }
        A = Eigen::umeyama(from, to, true);  // scan landmarks -> mean face's
        Eigen::MatrixX3d V1 = ((A.topLeftCorner<3, 3>() * V0.transpose()).colwise() + A.topRightCorner<3, 1>()).transpose();
        total *= std::cbrt(A.topLeftCorner<3, 3>().determinant());
        // ICP: the mean face's front area onto the scan (similarity), the scan moved by its inverse
        const MeshClosestPoint bvh(V1, scan.triangles);
        const Eigen::Matrix3Xd P = rowsOf(m.rig.neutral.vertices, front);
        Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
        for (int it = 0; it < 30; ++it) {
            Eigen::Matrix3Xd Q(3, P.cols());
            for (Eigen::Index k = 0; k < P.cols(); ++k)
                Q.col(k) = bvh.query(T.topLeftCorner<3, 3>() * P.col(k) + T.topRightCorner<3, 1>()).point;
            T = Eigen::umeyama(P, Q, true);
        }
        const Eigen::Matrix4d Ti = T.inverse();
        V0 = ((Ti.topLeftCorner<3, 3>() * V1.transpose()).colwise() + Ti.topRightCorner<3, 1>()).transpose();
        total /= std::cbrt(T.topLeftCorner<3, 3>().determinant());
        std::printf("scan placement round %d: %zu dlib landmarks on the scan, landmark similarity scale %.3f, ICP scale %.3f\n",
                    round, use.size(), std::cbrt(A.topLeftCorner<3, 3>().determinant()),
                    std::cbrt(T.topLeftCorner<3, 3>().determinant()));
    }
    const Eigen::MatrixX3d& N = m.rig.neutral.vertices;
    const std::vector<int>& lmv = detectorVertices(m);
    std::printf("scan scale: %.4f scan units per cm (the mean ICT face's size); outer eye corners (36-45) %.1f mm, "
                "inner (39-42) %.1f mm apart on the mean face\n",
                10.0 / (mmM * total), mmM * (N.row(lmv[36]) - N.row(lmv[45])).norm(), mmM * (N.row(lmv[39]) - N.row(lmv[42])).norm());
    scan.vertices = V0;
    scan.units = m.rig.neutral.units;
    updateNormals(scan);
    return scan;
}

void writeLandmarks(const std::string& path, const FaceLandmarks& lm, cv::Size size) {
    std::ofstream f(path);
    f << size.width << " " << size.height << "\n";
    for (const cv::Point2f& p : lm.points) f << p.x << " " << p.y << "\n";
    if (!f) throw IoError(path + ": cannot write");
}

void writeShape(const std::string& path, const FaceModel& m, const Eigen::MatrixX3d& V) {
    FaceMesh out = m.rig.neutral;
    out.vertices = V;
    writeMesh(path, out);
}

/// The model as the fit sees it, for a peer's driver (little-endian): int32 V, F, K (identity
/// modes), E (expression shapes); float64 neutral (V x 3, row-major, model units); int32 triangles
/// (F x 3); float64 identity modes (K x V x 3, deltas); float64 expression deltas (E x V x 3);
/// int32 the 68 detector landmark vertices; float64 millimetres per unit, identitySigma,
/// expressionSigma, landmarkSigma (FaceFitOptions defaults).
void writeModel(const std::string& path, const FaceModel& m) {
    std::ofstream f(path, std::ios::binary);
    auto i32 = [&](int v) { f.write(reinterpret_cast<const char*>(&v), 4); };
    auto f64 = [&](double v) { f.write(reinterpret_cast<const char*>(&v), 8); };
    auto mat = [&](const Eigen::MatrixX3d& A) {
        for (Eigen::Index r = 0; r < A.rows(); ++r)
            for (int c = 0; c < 3; ++c) f64(A(r, c));
    };
    i32(m.numVertices());
    i32(m.rig.neutral.numTriangles());
    i32(m.numIdentityModes());
    i32(m.rig.numShapes());
    mat(m.rig.neutral.vertices);
    for (Eigen::Index r = 0; r < m.rig.neutral.triangles.rows(); ++r)
        for (int c = 0; c < 3; ++c) i32(m.rig.neutral.triangles(r, c));
    for (const auto& I : m.identityModes) mat(I);
    for (const auto& B : m.rig.deltas) mat(B);
    for (int v : detectorVertices(m)) i32(v);
    const FaceFitOptions d;
    f64(millimetresPerUnit(m.rig.neutral.units));
    f64(d.identitySigma);
    f64(d.expressionSigma);
    f64(d.landmarkSigma);
    if (!f) throw IoError(path + ": cannot write");
}

struct Lps {
    FaceMesh scan;  ///< in the model's frame and units
    std::unique_ptr<MeshClosestPoint> bvh;
};

Lps loadLps(const std::string& data, const FaceModel& model, DlibLandmarkDetector& dlib, const std::vector<int>& front,
            cv::Mat* textureOut = nullptr) {
    const std::string dir = data + "/leeperrysmith/";
    cv::Mat texture = readColorImage(dir + "Map-COL.jpg");
    Lps l;
    l.scan = placeScan(readMesh(dir + "LeePerrySmith.obj"), texture, model, dlib, front);
    l.bvh = std::make_unique<MeshClosestPoint>(l.scan.vertices, l.scan.triangles);
    if (textureOut) *textureOut = texture;
    return l;
}

Eigen::MatrixX3d readShape(const std::string& path, const FaceModel& m) {
    const FaceMesh f = readMesh(path);
    if (f.numVertices() != m.numVertices())
        throw InvalidInputError(path + ": " + std::to_string(f.numVertices()) + " vertices, the model has " +
                                std::to_string(m.numVertices()));
    return f.vertices;
}

}  // namespace

/// The FaceFitOptions defaults, or with FIT_SPREAD=1|2|3 the mirror spread's landmark weights
/// (FaceFitOptions::mirrorSpreadWeighting PerLandmark | PerImage | PerImageAllTerms), as in face_fit_bench.
static FaceFitOptions benchFitOptions() {
    FaceFitOptions fo;
    if (const char* e = std::getenv("FIT_SPREAD"))
        fo.mirrorSpreadWeighting = std::atoi(e) == 1   ? MirrorSpreadWeighting::PerLandmark
                                   : std::atoi(e) == 2 ? MirrorSpreadWeighting::PerImage
                                   : std::atoi(e) == 3 ? MirrorSpreadWeighting::PerImageAllTerms
                                                       : MirrorSpreadWeighting::Off;
    return fo;
}

int main(int argc, char** argv) {
    std::vector<double> yaws{-20, 0, 20};
    std::vector<unsigned> seeds;
    int ictCases = 0;
    std::string dump, scoreLps, scoreTruth, scoreMesh;
    bool save = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--yaws" && i + 1 < argc) {
            yaws.clear();
            std::stringstream ss(argv[++i]);
            for (std::string t; std::getline(ss, t, ',');) yaws.push_back(std::atof(t.c_str()));
        } else if (a == "--ict" && i + 1 < argc) ictCases = std::atoi(argv[++i]);
        else if (a == "--seed" && i + 1 < argc) seeds.push_back(unsigned(std::atoi(argv[++i])));
        else if (a == "--dump" && i + 1 < argc) dump = argv[++i];
        else if (a == "--save") save = true;
        else if (a == "--score-lps" && i + 1 < argc) scoreLps = argv[++i];
        else if (a == "--score-ict" && i + 2 < argc) scoreTruth = argv[++i], scoreMesh = argv[++i];
        else {
            std::fprintf(stderr, "face_fit_scan_bench: unknown argument %s (see the source's head comment)\n", argv[i]);
            return 2;
        }
    }
    if (seeds.empty()) seeds.push_back(21);
    const std::string data = dataDir();
    if (data.empty() || !fs::exists(data + "/leeperrysmith/LeePerrySmith.obj")) {
        std::printf("skipped: ../shared/data/leeperrysmith (or WRINKLE_DATA_DIR) is absent\n");
        return 0;
    }
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    const std::vector<int> front = frontArea(model);
    DlibLandmarkOptions dlibOptions;
    dlibOptions.mirrorAverage = true;  // as `wrinkle-synth run` by default
    DlibLandmarkDetector dlib(dlibOptions);

    if (!scoreTruth.empty()) {  // a peer's fit of a face_fit_bench case, scored as face_fit_bench does
        const Eigen::MatrixX3d truth = readShape(scoreTruth, model), fitted = readShape(scoreMesh, model);
        std::printf("%s: aligned mean vertex error %.2f mm (front area %.2f), generic neutral %.2f (front %.2f)\n",
                    scoreMesh.c_str(), mm * alignedMeanVertexError(fitted, truth), mm * alignedMeanVertexError(fitted, truth, front),
                    mm * alignedMeanVertexError(model.rig.neutral.vertices, truth),
                    mm * alignedMeanVertexError(model.rig.neutral.vertices, truth, front));
        return 0;
    }
    cv::Mat texture;
    const Lps lps = loadLps(data, model, dlib, front, &texture);
    const SurfaceScore neutralScore = scoreOnSurface(rowsOf(model.rig.neutral.vertices, front), *lps.bvh, mm);
    if (!scoreLps.empty()) {
        const SurfaceScore s = scoreOnSurface(rowsOf(readShape(scoreLps, model), front), *lps.bvh, mm);
        std::printf("%s: to the LeePerrySmith scan, front area (%zu vertices): mean %.2f mm, median %.2f (alignment scale %.3f); "
                    "generic neutral %.2f / %.2f\n",
                    scoreLps.c_str(), front.size(), s.meanMm, s.medianMm, s.scale, neutralScore.meanMm, neutralScore.medianMm);
        return 0;
    }
    if (!dump.empty()) {
        fs::create_directories(dump);
        writeModel(dump + "/ict_model.bin", model);
    }

    // (a) the Lee Perry-Smith scan at each yaw
    std::printf("\nLeePerrySmith scan (CC BY 3.0, Infinite, 3D Head Scan by Lee Perry-Smith), front area %zu vertices\n",
                front.size());
    std::printf("case      yaw  | fitted mean mm (median) | generic neutral mean mm (median) | RMS px  focal px (1300)  s\n");
    double sumFit = 0, sumMean = 0;
    int used = 0;
    for (const double yaw : yaws) {
        const RenderResult r = renderScan(lps.scan, texture, scanPose(model, 0.6, yaw), mm / 1000.0);
        char name[64];
        std::snprintf(name, sizeof name, "lps_yaw%+03d", int(std::lround(yaw)));
        if (save) writeImage(std::string(name) + ".png", r.rgb);
        WrinkleSynthInput in;
        in.name = name;
        in.image = r.rgb;
        try {
            fitFaceToPhoto(in, model, benchFitOptions(), dlibOptions);
        } catch (const InvalidInputError& e) {
            std::printf("%-9s %5.1f  miss (%s)\n", name, yaw, e.what());
            continue;
        }
        const FaceFit& fit = *in.faceFit;
        const SurfaceScore s = scoreOnSurface(rowsOf(fit.mesh.vertices, front), *lps.bvh, mm);
        std::printf("%-9s %5.1f  | %6.2f (%5.2f) s %.3f      | %6.2f (%5.2f)                   | %5.2f  %6.0f  %.2f\n", name, yaw,
                    s.meanMm, s.medianMm, s.scale, neutralScore.meanMm, neutralScore.medianMm, fit.rmsPx,
                    fit.camera.intrinsics.fx, fit.seconds);
        sumFit += s.meanMm;
        sumMean += neutralScore.meanMm;
        ++used;
        if (!dump.empty()) {
            writeLandmarks(dump + "/" + name + ".lm", in.landmarks, r.rgb.size());
            writeShape(dump + "/" + name + ".libwrinkle.obj", model, fit.mesh.vertices);
        }
        if (save) {
            cv::Mat img = r.rgb.clone();
            const Eigen::MatrixX3d V = fit.mesh.vertices * (mm / 1000.0);
            for (int i = 0; i < 68; ++i) {
                Eigen::Vector2d p;
                fit.camera.projectWorld(V.row(fit.landmarkVertices[size_t(i)]).transpose(), p);
                cv::circle(img, in.landmarks.points[size_t(i)], 2, cv::Scalar(0, 255, 0), -1);
                cv::circle(img, cv::Point2f(float(p.x()), float(p.y())), 2, cv::Scalar(255, 0, 0), -1);
            }
            writeImage(std::string(name) + "_fit.png", img);
        }
    }
    if (used)
        std::printf("LeePerrySmith: %d of %zu yaws fitted; mean surface distance fitted %.2f mm, generic neutral %.2f mm; ratio %.2f\n",
                    used, yaws.size(), sumFit / used, sumMean / used, sumFit / sumMean);

    // (b) face_fit_bench --photo-look cases (the same generator and order as there)
    for (const unsigned seed : seeds) {
        if (ictCases <= 0) break;
        std::mt19937 rng(seed);
        std::normal_distribution<double> normal(0.0, 1.0);
        std::uniform_real_distribution<double> yawDist(-30.0, 30.0), pitchDist(-8.0, 8.0);
        double sF = 0, sN = 0;
        int n = 0;
        std::printf("\nface_fit_bench --photo-look --seed %u\ncase   yaw  pitch | fitted mm | generic neutral mm | RMS px\n", seed);
        for (int c = 0; c < ictCases; ++c) {
            Eigen::VectorXd id(model.numIdentityModes());
            for (int k = 0; k < id.size(); ++k) id[k] = normal(rng);
            const double yaw = yawDist(rng), pitch = pitchDist(rng);
            const Rig person = model.person(id);
            CaptureOptions co;
            co.intrinsics = benchCamera();
            co.depthNoise = true;
            const CaptureFrame f = renderCapture(person, Eigen::VectorXd::Zero(person.numShapes()),
                                                 frontalHeadPose(person, 0.6, yaw, pitch), co, seed * 100 + unsigned(c));
            const cv::Mat rgb = renderPhotoLook(f, {}, seed * 100 + unsigned(c));
            char name[64];
            std::snprintf(name, sizeof name, "ict_s%u_c%02d", seed, c);
            WrinkleSynthInput in;
            in.name = name;
            in.image = rgb;
            try {
                fitFaceToPhoto(in, model, benchFitOptions(), dlibOptions);
            } catch (const InvalidInputError& e) {
                std::printf("%-12s miss (%s)\n", name, e.what());
                continue;
            }
            const double eF = mm * alignedMeanVertexError(in.faceFit->mesh.vertices, person.neutral.vertices),
                         eN = mm * alignedMeanVertexError(model.rig.neutral.vertices, person.neutral.vertices);
            std::printf("%-12s %5.1f %5.1f | %6.2f    | %6.2f             | %5.2f\n", name, yaw, pitch, eF, eN, in.faceFit->rmsPx);
            sF += eF;
            sN += eN;
            ++n;
            if (!dump.empty()) {
                writeLandmarks(dump + "/" + name + ".lm", in.landmarks, rgb.size());
                writeShape(dump + "/" + name + ".libwrinkle.obj", model, in.faceFit->mesh.vertices);
                writeShape(dump + "/" + name + ".truth.obj", model, person.neutral.vertices);
            }
        }
        if (n)
            std::printf("seed %u: %d cases, mean vertex error fitted %.2f mm, generic neutral %.2f mm; ratio %.2f\n", seed, n, sF / n,
                        sN / n, sF / sN);
    }
    return 0;
}
