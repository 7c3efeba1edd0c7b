// Approximate camera from 68 landmarks (perspective-n-point), for photos without a capture camera.
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "wrinkle/error.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"

namespace wrinkle {

Camera fitCameraToLandmarks(const FaceMesh& mesh, const std::vector<int>& idx, const FaceLandmarks& lm, cv::Size size,
                            double metresPerUnit, double focalPx, double* rmsPx) {
    if (!lm.found()) throw InvalidInputError("fitCameraToLandmarks: no 68 landmarks (" + lm.reason + ")");
    if (idx.size() != lm.points.size()) throw InvalidInputError("fitCameraToLandmarks: need 68 landmark vertices");
    if (!(metresPerUnit > 0)) throw InvalidInputError("fitCameraToLandmarks: metresPerUnit must be > 0");
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < idx.size(); ++i) {
        if (idx[i] < 0 || idx[i] >= mesh.numVertices())
            throw InvalidInputError("fitCameraToLandmarks: landmark vertex " + std::to_string(idx[i]) + " out of range");
        const Eigen::Vector3d p = metresPerUnit * mesh.vertices.row(idx[i]).transpose();
        centre += p / double(idx.size());
        obj.emplace_back(p.x(), p.y(), p.z());
        img.emplace_back(lm.points[i].x, lm.points[i].y);
    }
    Camera c;
    c.intrinsics.width = size.width;
    c.intrinsics.height = size.height;
    c.intrinsics.fx = c.intrinsics.fy = focalPx > 0 ? focalPx : 1.2 * std::max(size.width, size.height);
    c.intrinsics.cx = (size.width - 1) * 0.5;
    c.intrinsics.cy = (size.height - 1) * 0.5;
    const cv::Matx33d K(c.intrinsics.fx, 0, c.intrinsics.cx, 0, c.intrinsics.fy, c.intrinsics.cy, 0, 0, 1);
    // frontal start: model y up -> image y down, face toward +z -> toward the camera
    const cv::Matx33d R0(1, 0, 0, 0, -1, 0, 0, 0, -1);
    cv::Mat rvec, tvec;
    cv::Rodrigues(R0, rvec);
    double w = 0;
    for (int i = 0; i < 17; ++i) w = std::max(w, std::abs(obj[i].x - centre.x()));
    const double facePx = std::max(1.0, double(lm.faceWidth()));
    const double depth = c.intrinsics.fx * 2 * w / facePx;
    const cv::Vec3d rc = R0 * cv::Vec3d(centre.x(), centre.y(), centre.z());
    tvec = (cv::Mat_<double>(3, 1) << -rc[0], -rc[1], depth - rc[2]);
    if (!cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE))
        throw SolverError("fitCameraToLandmarks: solvePnP failed");
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d Re;
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) Re(r, k) = R(r, k);
    c.worldToCamera = Pose::Identity();
    c.worldToCamera.linear() = Re;
    c.worldToCamera.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    if (rmsPx) {
        double se = 0;
        for (size_t i = 0; i < obj.size(); ++i) {
            Eigen::Vector2d p;
            c.projectWorld(Eigen::Vector3d(obj[i].x, obj[i].y, obj[i].z), p);
            se += (p - Eigen::Vector2d(img[i].x, img[i].y)).squaredNorm();
        }
        *rmsPx = std::sqrt(se / double(obj.size()));
    }
    return c;
}

}  // namespace wrinkle
