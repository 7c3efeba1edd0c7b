// Landmark sources shared code: mesh projection, JSON, and the no-dlib fallback.
#include "wrinkle/detect/landmarks.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

double FaceLandmarks::faceWidth() const {
    if (!found()) return 0.0;
    float lo = points[0].x, hi = points[0].x;
    for (const auto& p : points) {
        lo = std::min(lo, p.x);
        hi = std::max(hi, p.x);
    }
    return static_cast<double>(hi - lo);
}

std::string FaceLandmarks::report() const {
    std::ostringstream s;
    s << (source.empty() ? "landmarks" : source) << ": ";
    if (!found()) {
        s << "none (" << (reason.empty() ? "not run" : reason) << ")";
    } else {
        s << points.size() << " landmarks, face " << cvRound(faceBox.width) << "x" << cvRound(faceBox.height) << " at ("
          << cvRound(faceBox.x) << "," << cvRound(faceBox.y) << ")";
        if (facesFound > 1)
            s << (faceIndex == 0 ? " (largest of " : " (face " + std::to_string(faceIndex) + " by size of ") << facesFound
              << " faces)";
    }
    s.precision(3);
    s << ", " << seconds << " s";
    return s.str();
}

int mirroredLandmark(int i) {
    // iBUG 68: the image's left side first in each group
    // clang-format off
    static const int kMirror[kNumFaceLandmarks] = {
        16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0,  // jaw
        26, 25, 24, 23, 22, 21, 20, 19, 18, 17,                    // brows
        27, 28, 29, 30,                                            // nose bridge
        35, 34, 33, 32, 31,                                        // nose base
        45, 44, 43, 42, 47, 46,                                    // eye 36-41 <-> 42-47 (corner to corner)
        39, 38, 37, 36, 41, 40,
        54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55,            // outer lips
        64, 63, 62, 61, 60, 67, 66, 65};                           // inner lips
    // clang-format on
    if (i < 0 || i >= kNumFaceLandmarks)
        throw InvalidInputError("mirroredLandmark: landmark " + std::to_string(i) + " is not in 0-67");
    return kMirror[i];
}

std::vector<cv::Point2f> mirrorLandmarks(const std::vector<cv::Point2f>& points, int imageWidth) {
    if (static_cast<int>(points.size()) != kNumFaceLandmarks)
        throw InvalidInputError("mirrorLandmarks: need 68 points, got " + std::to_string(points.size()));
    std::vector<cv::Point2f> out(points.size());
    const float w1 = static_cast<float>(imageWidth - 1);
    for (int i = 0; i < kNumFaceLandmarks; ++i) {
        const cv::Point2f& p = points[size_t(i)];
        out[size_t(mirroredLandmark(i))] = cv::Point2f(w1 - p.x, p.y);
    }
    return out;
}

std::string defaultLandmarkModelPath() { return "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"; }

std::string defaultCacheDir() {
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    if (xdg && xdg[0] == '/') return std::string(xdg) + "/libwrinkle";
    const char* home = std::getenv("HOME");
    if (home && home[0] != '\0') return std::string(home) + "/.cache/libwrinkle";
    return "";
}

FaceLandmarks projectMeshLandmarks(const Eigen::MatrixX3d& vertices, const std::vector<int>& idx, const Camera& camera) {
    const auto t0 = std::chrono::steady_clock::now();
    if (static_cast<int>(idx.size()) != kNumFaceLandmarks)
        throw InvalidInputError("projectMeshLandmarks: need " + std::to_string(kNumFaceLandmarks) + " landmark vertices, got " +
                                std::to_string(idx.size()));
    FaceLandmarks lm;
    lm.source = "mesh";
    std::vector<cv::Point2f> pts;
    for (int i : idx) {
        if (i < 0 || i >= vertices.rows())
            throw InvalidInputError("projectMeshLandmarks: landmark vertex " + std::to_string(i) + " out of range (mesh has " +
                                    std::to_string(vertices.rows()) + " vertices)");
        Eigen::Vector2d px;
        if (!camera.projectWorld(vertices.row(i).transpose(), px) || !px.allFinite()) {
            lm.reason = "landmark vertex " + std::to_string(i) + " is behind the camera";
            return lm;
        }
        pts.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
    }
    lm.points = pts;
    lm.faceBox = cv::boundingRect(pts);
    lm.facesFound = 1;
    lm.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return lm;
}

MeshLandmarkDetector::MeshLandmarkDetector(FaceMesh mesh, std::vector<int> landmarkVertices, Camera camera)
    : mesh_(std::move(mesh)), landmarkVertices_(std::move(landmarkVertices)), camera_(camera) {
    mesh_.validate("MeshLandmarkDetector mesh");
    if (static_cast<int>(landmarkVertices_.size()) != kNumFaceLandmarks)
        throw InvalidInputError("MeshLandmarkDetector: need 68 landmark vertices, got " + std::to_string(landmarkVertices_.size()));
}

FaceLandmarks MeshLandmarkDetector::detect(const cv::Mat& image) {
    if (image.empty()) throw InvalidInputError("MeshLandmarkDetector: empty image");
    const auto& k = camera_.intrinsics;
    if (k.width > 0 && k.height > 0 && (image.cols != k.width || image.rows != k.height)) {
        FaceLandmarks lm;
        lm.source = "mesh";
        lm.reason = "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) + " but the camera is " +
                    std::to_string(k.width) + "x" + std::to_string(k.height);
        return lm;
    }
    return projectMeshLandmarks(mesh_.vertices, landmarkVertices_, camera_);
}

nlohmann::json toJson(const FaceLandmarks& lm) {
    nlohmann::json j;
    j["source"] = lm.source;
    j["faces_found"] = lm.facesFound;
    if (!lm.faceBoxes.empty()) {
        nlohmann::json faces = nlohmann::json::array();
        for (size_t i = 0; i < lm.faceBoxes.size(); ++i) {
            const auto& b = lm.faceBoxes[i];
            faces.push_back({{"index", i}, {"box", {b.x, b.y, b.width, b.height}}, {"used", int(i) == lm.faceIndex}});
        }
        j["faces"] = faces;
        j["face_index"] = lm.faceIndex;
    }
    if (!lm.found()) {
        j["points"] = nlohmann::json::array();
        j["reason"] = lm.reason;
        return j;
    }
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : lm.points) pts.push_back({p.x, p.y});
    j["points"] = pts;
    j["face_box"] = {lm.faceBox.x, lm.faceBox.y, lm.faceBox.width, lm.faceBox.height};
    if (lm.mirrorSpread.size() == static_cast<size_t>(kNumFaceLandmarks)) j["mirror_spread"] = lm.mirrorSpread;
    return j;
}

std::vector<int> landmarkVerticesFromJson(const nlohmann::json& j, const std::string& what, int numVertices) {
    const nlohmann::json* a = &j;
    if (j.is_object()) {
        if (j.contains("idx_to_landmark_verts")) a = &j["idx_to_landmark_verts"];
        else if (j.contains("landmarks")) a = &j["landmarks"];
        else throw InvalidInputError(what + ": expected an array or 'idx_to_landmark_verts'");
    }
    if (!a->is_array()) throw InvalidInputError(what + ": landmark vertices must be an array of integers");
    std::vector<int> v;
    for (const auto& x : *a) {
        if (!x.is_number_integer()) throw InvalidInputError(what + ": landmark vertices must be integers");
        v.push_back(x.get<int>());
    }
    if (static_cast<int>(v.size()) != kNumFaceLandmarks)
        throw InvalidInputError(what + ": expected 68 landmark vertices (iBUG order), got " + std::to_string(v.size()));
    if (numVertices > 0)
        for (size_t i = 0; i < v.size(); ++i)
            if (v[i] < 0 || v[i] >= numVertices)
                throw InvalidInputError(what + ": landmark " + std::to_string(i) + " is vertex " + std::to_string(v[i]) +
                                        ", out of range for a mesh of " + std::to_string(numVertices) + " vertices");
    return v;
}

FaceLandmarks landmarksFromJson(const nlohmann::json& j, const std::string& what) {
    const nlohmann::json* pts = &j;
    if (j.is_object()) {
        if (!j.contains("points")) throw InvalidInputError(what + ": missing key 'points'");
        pts = &j["points"];
    }
    if (!pts->is_array() || pts->size() != static_cast<size_t>(kNumFaceLandmarks))
        throw InvalidInputError(what + ": expected 68 [x, y] points");
    FaceLandmarks lm;
    lm.source = "json";
    for (const auto& p : *pts) {
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
            throw InvalidInputError(what + ": every point must be [x, y] numbers");
        const double x = p[0].get<double>(), y = p[1].get<double>();
        if (!std::isfinite(x) || !std::isfinite(y)) throw InvalidInputError(what + ": non-finite point");
        lm.points.emplace_back(static_cast<float>(x), static_cast<float>(y));
    }
    lm.faceBox = cv::boundingRect(lm.points);
    if (j.is_object() && j.contains("face_box") && j["face_box"].is_array() && j["face_box"].size() == 4) {
        const auto& b = j["face_box"];
        lm.faceBox = cv::Rect2f(b[0].get<float>(), b[1].get<float>(), b[2].get<float>(), b[3].get<float>());
    }
    if (j.is_object() && j.contains("mirror_spread")) {
        const auto& sp = j["mirror_spread"];
        if (!sp.is_array() || sp.size() != static_cast<size_t>(kNumFaceLandmarks))
            throw InvalidInputError(what + ": 'mirror_spread' must be 68 numbers");
        for (const auto& v : sp) {
            if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0)
                throw InvalidInputError(what + ": 'mirror_spread' must be finite numbers >= 0");
            lm.mirrorSpread.push_back(v.get<float>());
        }
    }
    lm.facesFound = 1;
    return lm;
}

FaceLandmarks LandmarkDetector::detectInRegion(const cv::Mat& image, const cv::Rect& region, double searchScale) {
    if (image.empty()) throw InvalidInputError("LandmarkDetector: empty image");
    if (!(searchScale > 0 && searchScale <= 1))
        throw InvalidInputError("LandmarkDetector::detectInRegion: search scale " + std::to_string(searchScale) +
                                " is not in (0, 1]");
    const cv::Rect crop = region & cv::Rect(0, 0, image.cols, image.rows);
    if (crop.width < 16 || crop.height < 16) {
        FaceLandmarks lm;
        lm.reason = "search region outside the image or too small";
        return lm;
    }
    FaceLandmarks lm = detect(image(crop));
    const cv::Point2f at(static_cast<float>(crop.x), static_cast<float>(crop.y));
    for (auto& p : lm.points) p += at;
    lm.faceBox.x += at.x, lm.faceBox.y += at.y;
    for (auto& b : lm.faceBoxes) b.x += at.x, b.y += at.y;
    return lm;
}

#if !WRINKLE_HAVE_DLIB
// Built without dlib (dlib_landmarks.cpp is excluded by CMake): a clear error.
struct DlibLandmarkDetector::Impl {};
DlibLandmarkDetector::DlibLandmarkDetector(const DlibLandmarkOptions&) {
    throw Error("DlibLandmarkDetector: libwrinkle was built without dlib (install libdlib-dev and reconfigure); "
                "give landmarks from a fitted mesh or a JSON file instead");
}
DlibLandmarkDetector::~DlibLandmarkDetector() = default;
FaceLandmarks DlibLandmarkDetector::detect(const cv::Mat&) { throw Error("DlibLandmarkDetector: built without dlib"); }
FaceLandmarks DlibLandmarkDetector::detectInBox(const cv::Mat&, const cv::Rect2f&) {
    throw Error("DlibLandmarkDetector: built without dlib");
}
FaceLandmarks DlibLandmarkDetector::detectInRegion(const cv::Mat&, const cv::Rect&, double) {
    throw Error("DlibLandmarkDetector: built without dlib");
}
double DlibLandmarkDetector::loadSeconds() const { return 0.0; }
const std::string& DlibLandmarkDetector::loadReport() const {
    static const std::string none = "built without dlib";
    return none;
}
#endif

}  // namespace wrinkle
