// Preview images: front + three-quarter views with a camera fitted to the mesh.
#include "wrinkle/render/preview.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle {

namespace {

Eigen::Vector3d valueColour(double t, const Eigen::Vector3d& skin) {
    t = std::clamp(t, -1.0, 1.0);
    const Eigen::Vector3d blue(0.95, 0.45, 0.1), red(0.1, 0.15, 0.95);  // BGR
    return t < 0 ? Eigen::Vector3d(skin * (1 + t) + blue * (-t)) : Eigen::Vector3d(skin * (1 - t) + red * t);
}

double robustRange(const float* v, size_t n) {
    double m = 0;
    for (size_t i = 0; i < n; ++i) m = std::max(m, static_cast<double>(std::abs(v[i])));
    return m > 0 ? m : 1.0;
}

}  // namespace

cv::Mat renderPreview(const FaceMesh& mesh, const PreviewOptions& o) {
    mesh.validate("preview");
    if (o.viewWidth < 16 || o.viewHeight < 16 || o.viewWidth > 8192 || o.viewHeight > 8192)
        throw InvalidInputError("preview: view size must be 16..8192 pixels");
    if (o.vertexValues.size() > 0 && o.vertexValues.size() != mesh.numVertices())
        throw InvalidInputError("preview: vertexValues has " + std::to_string(o.vertexValues.size()) +
                                " entries for " + std::to_string(mesh.numVertices()) + " vertices");
    const Eigen::MatrixX3d V = mesh.vertices * o.rotation.transpose();
    const Eigen::Vector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    const double radius = std::max({0.5 * (hi - lo).maxCoeff(), 1e-12});

    RenderOptions ro;
    ro.metresPerUnit = 1.0 / radius;  // the mesh becomes ~1 m in radius, whatever its units
    ro.lights = {DirectionalLight{Eigen::Vector3d(-0.4, -0.5, -1.0), 0.65},
                 DirectionalLight{Eigen::Vector3d(0.8, -0.1, -0.6), 0.2}};
    ro.ambient = 0.22;
    ro.background = cv::Vec3b(48, 44, 40);
    ro.albedoTexture = o.albedoTexture;
    const Eigen::Vector3d skin(ro.albedo[0], ro.albedo[1], ro.albedo[2]);
    if (o.vertexValues.size() > 0) {
        double range = o.valueRange;
        if (!(range > 0)) range = std::max(o.vertexValues.cwiseAbs().maxCoeff(), 1e-12);
        ro.vertexColors.resize(mesh.numVertices(), 3);
        for (int i = 0; i < mesh.numVertices(); ++i)
            ro.vertexColors.row(i) = valueColour(o.vertexValues[i] / range, skin).transpose();
    }
    if (!o.heightMap.empty()) {
        if (o.heightMap.type() != CV_32F) throw InvalidInputError("preview: heightMap must be CV_32F (mm)");
        ro.heightMap = o.heightMap;
        ro.heightDisplacesDepth = false;
        if (o.colourByHeight) {
            const cv::Mat h = o.heightMap.isContinuous() ? o.heightMap : o.heightMap.clone();
            const double range = o.valueRange > 0 ? o.valueRange : robustRange(h.ptr<float>(0), h.total());
            cv::Mat tex(h.size(), CV_8UC3);
            for (int y = 0; y < h.rows; ++y)
                for (int x = 0; x < h.cols; ++x) {
                    const Eigen::Vector3d c = valueColour(h.at<float>(y, x) / range, skin);
                    tex.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(255 * c[0]),
                                                        cv::saturate_cast<uchar>(255 * c[1]),
                                                        cv::saturate_cast<uchar>(255 * c[2]));
                }
            ro.albedoTexture = tex;
        }
    }
    FaceMesh m = mesh;
    m.vertices = V;
    m.normals.resize(0, 3);
    m.units = "unknown";

    const bool two = o.threeQuarterYawDeg != 0.0;
    cv::Mat out(o.viewHeight, two ? 2 * o.viewWidth : o.viewWidth, CV_8UC3);
    const double distance = 4.0;  // in units of the (normalized) radius
    Camera cam;
    cam.intrinsics.width = o.viewWidth;
    cam.intrinsics.height = o.viewHeight;
    cam.intrinsics.cx = (o.viewWidth - 1) / 2.0;
    cam.intrinsics.cy = (o.viewHeight - 1) / 2.0;
    const double f = 0.5 * std::min(o.viewWidth, o.viewHeight) * distance / 1.15;
    cam.intrinsics.fx = cam.intrinsics.fy = f;
    for (int view = 0; view < (two ? 2 : 1); ++view) {
        const double yaw = view == 0 ? 0.0 : o.threeQuarterYawDeg * M_PI / 180.0;
        Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();  // model y up, z toward viewer
        Pose p = Pose::Identity();
        p.linear() = flip * Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
        p.translation() = -p.linear() * (centre / radius) + Eigen::Vector3d(0, 0, distance);
        cam.worldToCamera = p;
        const RenderResult r = render(m, cam, ro);
        r.rgb.copyTo(out(cv::Rect(view * o.viewWidth, 0, o.viewWidth, o.viewHeight)));
    }
    if (!o.title.empty())
        cv::putText(out, o.title, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(235, 235, 235), 1,
                    cv::LINE_AA);
    return out;
}

void writePreview(const std::string& path, const FaceMesh& mesh, const PreviewOptions& options) {
    writeImage(path, renderPreview(mesh, options));
}

}  // namespace wrinkle
