// One synthetic RGB-D frame of a posed rig: render + Kinect-like noise.
#include "wrinkle/facelab/capture_scene.hpp"

#include <cmath>

#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {
double metresPerUnitOf(const Rig& rig) {
    try {
        return millimetresPerUnit(rig.neutral.units) / 1000.0;
    } catch (const InvalidInputError&) {
        throw InvalidInputError("capture: rig units '" + rig.neutral.units + "' unknown (need mm, cm or m)");
    }
}
}  // namespace

Pose frontalHeadPose(const Rig& rig, double distanceM, double yawDeg, double pitchDeg, double rollDeg) {
    if (!(distanceM > 0)) throw InvalidInputError("frontalHeadPose: distance must be > 0");
    if (rig.numVertices() == 0) throw InvalidInputError("frontalHeadPose: empty rig");
    const double s = metresPerUnitOf(rig);
    const Eigen::Vector3d lo = rig.neutral.vertices.colwise().minCoeff(), hi = rig.neutral.vertices.colwise().maxCoeff();
    const Eigen::Vector3d c = 0.5 * s * (lo + hi);
    const double d2r = M_PI / 180.0;
    const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();  // head y up, z out -> camera y down, z away
    const Eigen::Matrix3d turn = (Eigen::AngleAxisd(yawDeg * d2r, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(pitchDeg * d2r, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(rollDeg * d2r, Eigen::Vector3d::UnitZ()))
                                     .toRotationMatrix();
    Pose p = Pose::Identity();
    p.linear() = flip * turn;
    p.translation() = Eigen::Vector3d(0, 0, distanceM) - p.linear() * c;
    return p;
}

CaptureFrame renderCapture(const Rig& rig, const Eigen::VectorXd& weights, const Pose& headPose,
                           const CaptureOptions& o, std::uint64_t seed) {
    if (weights.size() != rig.numShapes())
        throw InvalidInputError("renderCapture: " + std::to_string(weights.size()) + " weights for a rig of " +
                                std::to_string(rig.numShapes()) + " shapes");
    if (!weights.allFinite()) throw InvalidInputError("renderCapture: a weight is not finite");
    const double s = metresPerUnitOf(rig);
    CaptureFrame fr;
    fr.weights = weights;
    fr.headPose = headPose;
    fr.intrinsics = o.intrinsics;
    const Eigen::MatrixX3d V = rig.numShapes() > 0 ? rig.reconstruct(weights) : rig.neutral.vertices;
    Camera cam;
    cam.intrinsics = o.intrinsics;
    cam.worldToCamera = headPose;
    RenderOptions ro = o.render;
    ro.metresPerUnit = s;
    if (o.wrinkles)
        ro.heightMap = composeWrinkleHeight(*o.wrinkles, wrinkleActivation(rig.names, weights, o.wrinkleRestAmplitude));
    fr.clean = render(rig.neutral, V, cam, ro);
    fr.depth = o.depthNoise ? applyKinectNoise(fr.clean.depth, fr.clean.normals, o.intrinsics, o.noise, seed)
                            : fr.clean.depth.clone();
    fr.rgb = o.rgbNoise ? applyRgbNoise(fr.clean.rgb, o.rgb, seed ^ 0xA5A5A5A5ULL) : fr.clean.rgb.clone();
    fr.cameraVertices = ((headPose.linear() * (s * V.transpose())).colwise() + headPose.translation()).transpose();
    for (int idx : rig.landmarkVertices) {
        const Eigen::Vector3d p = fr.cameraVertices.row(idx).transpose();
        Eigen::Vector2d px(-1, -1);
        bool visible = false;
        if (p.z() > 0) {
            px = o.intrinsics.project(p);
            const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
            if (x >= 0 && y >= 0 && x < o.intrinsics.width && y < o.intrinsics.height) {
                const float zb = fr.clean.depth.at<float>(y, x);
                visible = zb > 0 && p.z() <= zb + 0.01;
            }
        }
        fr.landmarks.push_back(px);
        fr.landmarkVisible.push_back(visible);
    }
    return fr;
}

}  // namespace wrinkle
