// Detector landmark vertices of a face model, from face-lab renders.
#include "wrinkle/facelab/landmark_calibration.hpp"

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <random>

#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/photo_look.hpp"

namespace wrinkle {

std::string LandmarkCalibration::report() const {
    char b[160];
    std::snprintf(b, sizeof b, "detector landmarks calibrated on %d renders: inner vertices moved %.2f mm on average",
                  rendersUsed, meanShiftMm);
    return b;
}

LandmarkCalibration calibrateDetectorLandmarks(const FaceModel& model, LandmarkDetector& detector,
                                               const LandmarkCalibrationOptions& o) {
    if (model.rig.landmarkVertices.size() != 68)
        throw InvalidInputError("calibrateDetectorLandmarks: " + model.name + " has no 68 landmark vertices");
    if (o.renders < 1) throw InvalidInputError("calibrateDetectorLandmarks: renders must be >= 1");
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    std::mt19937_64 rng(o.seed);
    std::normal_distribution<double> n01;
    std::uniform_real_distribution<double> turn(-1.0, 1.0);
    // each landmark's hits: the surface point on the mean face and the triangle it is in
    struct Hit {
        Eigen::Vector3d point;
        int triangle;
    };
    std::vector<std::vector<Hit>> hits(68);
    LandmarkCalibration out;
    const FaceMesh& mean = model.rig.neutral;
    for (int r = 0; r < o.renders; ++r) {
        Eigen::VectorXd id(model.numIdentityModes());
        for (Eigen::Index k = 0; k < id.size(); ++k) id[k] = n01(rng);
        const Rig person = model.person(id);
        CaptureOptions co;
        co.intrinsics.width = 720;
        co.intrinsics.height = 900;
        co.intrinsics.fx = co.intrinsics.fy = 1300;
        co.intrinsics.cx = 359.5;
        co.intrinsics.cy = 449.5;
        const double yaw = o.maxYawDeg * turn(rng), pitch = o.maxYawDeg / 3 * turn(rng);
        const CaptureFrame f = renderCapture(person, Eigen::VectorXd::Zero(person.numShapes()),
                                             frontalHeadPose(person, 0.6, yaw, pitch), co, o.seed + std::uint64_t(r));
        const FaceLandmarks lm = detector.detect(o.photoLook ? renderPhotoLook(f, {}, o.seed + std::uint64_t(r)) : f.rgb);
        if (!lm.found()) continue;
        ++out.rendersUsed;
        for (int i = 17; i < 68; ++i) {
            const int x = int(std::lround(lm.points[size_t(i)].x)), y = int(std::lround(lm.points[size_t(i)].y));
            if (x < 0 || y < 0 || x >= f.rgb.cols || y >= f.rgb.rows) continue;
            const int tri = f.clean.triangleId.at<int>(y, x);
            if (tri < 0) continue;  // e.g. an eye landmark over the eye opening
            const cv::Vec3f b = f.clean.barycentric.at<cv::Vec3f>(y, x);
            Eigen::Vector3d p = Eigen::Vector3d::Zero();  // the same surface point on the mean face
            for (int j = 0; j < 3; ++j) p += double(b[j]) * mean.vertices.row(mean.triangles(tri, j)).transpose();
            hits[size_t(i)].push_back({p, tri});
        }
    }
    if (out.rendersUsed == 0) throw Error("calibrateDetectorLandmarks: the detector found no face in any render");
    out.vertices = model.rig.landmarkVertices;
    out.spreadMm.assign(68, 0.0);
    double moved = 0;
    int n = 0;
    for (int i = 17; i < 68; ++i) {
        const std::vector<Hit>& h = hits[size_t(i)];
        if (h.empty()) continue;
        // robust centre: the coordinate-wise median, then the mean of the hits within 5 mm of it
        // (a point that slips onto another surface, e.g. the inner lip or the far cheek, is
        // centimetres away and would drag a plain mean inside the head)
        Eigen::Vector3d median;
        for (int c = 0; c < 3; ++c) {
            std::vector<double> x;
            for (const Hit& q : h) x.push_back(q.point[c]);
            std::nth_element(x.begin(), x.begin() + Eigen::Index(x.size() / 2), x.end());
            median[c] = x[x.size() / 2];
        }
        Eigen::Vector3d m = Eigen::Vector3d::Zero();
        std::vector<const Hit*> inliers;
        for (const Hit& q : h)
            if (mm * (q.point - median).norm() <= 5.0) {
                inliers.push_back(&q);
                m += q.point;
            }
        if (inliers.empty()) continue;
        m /= double(inliers.size());
        double sq = 0;
        for (const Hit* q : inliers) sq += (q->point - m).squaredNorm();
        out.spreadMm[size_t(i)] = mm * std::sqrt(sq / double(inliers.size()));
        // the vertex nearest to the centre among those of the triangles hit (the mean of points
        // on the upper and the lower lip lies inside the mouth, where the nearest vertex of the
        // whole mesh can be the mouth's inner wall, 1-2 cm back)
        int best = -1;
        double bestD = std::numeric_limits<double>::infinity();
        for (const Hit* q : inliers)
            for (int j = 0; j < 3; ++j) {
                const int v = mean.triangles(q->triangle, j);
                const double d = (mean.vertices.row(v) - m.transpose()).squaredNorm();
                if (d < bestD) {
                    bestD = d;
                    best = v;
                }
            }
        moved += mm * (mean.vertices.row(best) - mean.vertices.row(out.vertices[size_t(i)])).norm();
        ++n;
        out.vertices[size_t(i)] = best;
    }
    out.meanShiftMm = n ? moved / n : 0.0;
    return out;
}

}  // namespace wrinkle
