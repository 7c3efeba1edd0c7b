// The height map's shading normals as a buffer (see shading_normals.hpp); the tilt is the renderer's own.
#include "wrinkle/render/shading_normals.hpp"

#include "render/detail_sampling.hpp"
#include "render/detail_tilt.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

cv::Mat heightShadingNormals(const FaceMesh& mesh, const Camera& camera, const RenderResult& view,
                             const cv::Mat& heightMapMm, double metresPerUnit) {
    if (!mesh.hasUvs()) throw InvalidInputError("heightShadingNormals: the mesh has no UVs");
    if (heightMapMm.empty() || heightMapMm.type() != CV_32F) throw InvalidInputError("heightShadingNormals: the height map must be CV_32F (mm)");
    if (view.triangleId.type() != CV_32S || view.barycentric.type() != CV_32FC3 ||
        view.barycentric.size() != view.triangleId.size())
        throw InvalidInputError("heightShadingNormals: the render has no triangle-id (CV_32S) and barycentric (CV_32FC3) buffers of one size");
    const double scale = resolveMetresPerUnit(mesh, metresPerUnit);
    const Eigen::Matrix3d R = camera.worldToCamera.linear();
    const Eigen::Vector3d t = camera.worldToCamera.translation();
    const Eigen::MatrixX3d Nw = mesh.hasNormals() ? mesh.normals : computeVertexNormals(mesh.vertices, mesh.triangles);
    const detail::HeightGradient hg(heightMapMm);
    auto P = [&](int i) { return Eigen::Vector3d(R * (scale * mesh.vertices.row(i).transpose()) + t); };
    cv::Mat out(view.triangleId.size(), CV_32FC3, cv::Scalar(0, 0, 0));
    for (int y = 0; y < out.rows; ++y)
        for (int x = 0; x < out.cols; ++x) {
            const int f = view.triangleId.at<int>(y, x);
            if (f < 0) continue;
            if (f >= mesh.numTriangles()) throw InvalidInputError("heightShadingNormals: the render is not of this mesh");
            const int ia = mesh.triangles(f, 0), ib = mesh.triangles(f, 1), ic = mesh.triangles(f, 2);
            const cv::Vec3f w = view.barycentric.at<cv::Vec3f>(y, x);
            const Eigen::Vector3d pa = P(ia), pb = P(ib), pc = P(ic);
            const bool back = (pb - pa).cross(pc - pa).dot(pa) > 0;
            Eigen::Vector3d n = R * (w[0] * Nw.row(ia).transpose() + w[1] * Nw.row(ib).transpose() + w[2] * Nw.row(ic).transpose());
            if (n.squaredNorm() < 1e-20) n = (pb - pa).cross(pc - pa);
            n.normalize();
            if (back) n = -n;
            const int ta = mesh.uvTriangles(f, 0), tb = mesh.uvTriangles(f, 1), tc = mesh.uvTriangles(f, 2);
            const Eigen::Vector2d ua = mesh.uvs.row(ta).transpose(), ub = mesh.uvs.row(tb).transpose(),
                                  uc = mesh.uvs.row(tc).transpose();
            const Eigen::Vector2d uv = w[0] * ua + w[1] * ub + w[2] * uc;
            double h = 0, hu = 0, hv = 0;
            hg.sample(uv.x(), uv.y(), h, hu, hv);
            const Eigen::Vector3d ns = detail::tiltedNormal(pa, pb, pc, ua, ub, uc, n, hu, hv);
            out.at<cv::Vec3f>(y, x) = cv::Vec3f(float(ns.x()), float(ns.y()), float(ns.z()));
        }
    return out;
}

}  // namespace wrinkle
