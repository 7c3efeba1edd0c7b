// Stage: the photo's 68 landmarks (given, from the mesh's landmark vertices, or dlib).
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "pipeline/detail_stages.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/uv_raster.hpp"

namespace wrinkle::detail {

namespace {
/// Landmarks from the mesh's landmark vertices read through its UVs (texture-space photos).
FaceLandmarks uvLandmarks(const FaceMesh& mesh, const std::vector<int>& idx, cv::Size size) {
    FaceLandmarks lm;
    lm.source = "mesh";
    std::vector<Eigen::Vector2d> uv(mesh.numVertices(), Eigen::Vector2d(NAN, NAN));
    for (int f = 0; f < mesh.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(uv[mesh.triangles(f, k)].x())) uv[mesh.triangles(f, k)] = mesh.uvs.row(mesh.uvTriangles(f, k)).transpose();
    for (int i : idx) {
        if (i < 0 || i >= mesh.numVertices()) throw InvalidInputError("landmark vertex " + std::to_string(i) + " out of range");
        if (!std::isfinite(uv[i].x())) {
            lm.reason = "landmark vertex " + std::to_string(i) + " has no UV";
            lm.points.clear();
            return lm;
        }
        const Eigen::Vector2d p = uvToTexel(uv[i], size.width, size.height);
        lm.points.emplace_back(float(p.x()), float(p.y()));
    }
    lm.faceBox = cv::boundingRect(lm.points);
    lm.facesFound = 1;
    return lm;
}

}  // namespace

FaceLandmarks findLandmarks(const PipelineContext& c) {
    const WrinkleSynthInput& in = c.in;
    const WrinkleSynthOptions& opt = c.opt;
    const cv::Mat& image = c.image;
    const cv::Size size = c.size;
    const bool camera = c.camera;
    const double mpu = c.mpu;
    FaceLandmarks lm = in.landmarks;
    if (!lm.found() && !in.landmarkVertices.empty()) {
        if (camera) lm = projectMeshLandmarks(in.mesh.vertices * mpu, in.landmarkVertices, in.mapping.camera);
        else lm = uvLandmarks(in.mesh, in.landmarkVertices, size);
    } else if (!lm.found()) {
        DlibLandmarkOptions lo;
        if (!opt.landmarkModel.empty()) lo.modelPath = opt.landmarkModel;
        DlibLandmarkDetector det(lo);
        lm = det.detect(image);
    }
    return lm;
}

}  // namespace wrinkle::detail
