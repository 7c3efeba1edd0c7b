// face-track run: wrinkle maps, wrinkled preview (see run_wrinkles.hpp).
#include "run_wrinkles.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle::cli {

std::string RunWrinkles::describe() const {
    if (maps.empty()) return "no wrinkle maps";
    return std::to_string(maps.size()) + " wrinkle maps " + std::to_string(maps[0].width()) + "x" + std::to_string(maps[0].height());
}

RunWrinkles loadRunWrinkles(const std::string& spec, const Rig& rig) {
    RunWrinkles w;
    if (!std::filesystem::is_directory(spec) || !std::filesystem::exists(spec + "/manifest.json")) return w;
    RigFolderInfo info;
    readRigFolder(spec, &info);
    for (auto& m : readRigWrinkleMaps(info))
        if (rig.find(m.name) >= 0) w.maps.push_back(std::move(m));
    if (!w.maps.empty()) w.blender = std::make_shared<WrinkleMapBlender>(w.maps);
    return w;
}

cv::Mat wrinkledPreview(const Frame& f, const Rig& rig, const TrackResult& r, double mpu, const RunWrinkles& w,
                        int height) {
    cv::Mat input;
    if (!f.rgb.empty()) input = f.rgb;
    else if (!f.depth.empty()) f.depth.convertTo(input, CV_8U, 255.0 / 2.0), cv::cvtColor(input, input, cv::COLOR_GRAY2BGR);
    else input = cv::Mat(f.intrinsics.height, f.intrinsics.width, CV_8UC3, cv::Scalar(40, 0, 0));
    Camera cam;
    cam.intrinsics = f.intrinsics;
    cam.worldToCamera = r.pose;
    // The face's box in the frame (projected tracked vertices), with a margin, square-ish.
    cv::Rect box(0, 0, input.cols, input.rows);
    if (r.vertices.rows() == rig.numVertices()) {
        double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
        for (int v = 0; v < r.vertices.rows(); ++v) {
            Eigen::Vector2d p;
            if (!cam.projectWorld(mpu * r.vertices.row(v).transpose(), p)) continue;
            x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
        }
        if (x1 > x0 && y1 > y0) {
            const double m = 0.12 * std::max(x1 - x0, y1 - y0);
            const cv::Rect b(int(std::floor(x0 - m)), int(std::floor(y0 - m)), int(std::ceil(x1 - x0 + 2 * m)),
                             int(std::ceil(y1 - y0 + 2 * m)));
            const cv::Rect clipped = b & box;
            if (clipped.area() > 64) box = clipped;
        }
    }
    if (box.width <= 0 || box.height <= 0) box = cv::Rect(0, 0, std::max(1, input.cols), std::max(1, input.rows));
    if (input.empty()) input = cv::Mat(box.size(), CV_8UC3, cv::Scalar(40, 0, 0));  // a frame with no image and no size
    const double s = double(height) / box.height;
    const cv::Size out(std::max(1, int(std::lround(box.width * s))), height);
    cv::Mat left;
    cv::resize(input(box), left, out, 0, 0, cv::INTER_CUBIC);
    cv::Mat right(out, CV_8UC3, cv::Scalar(0, 0, 0));
    if (r.vertices.rows() == rig.numVertices()) {
        Camera zoom = cam;  // the same view, cropped to the box and scaled
        zoom.intrinsics.fx *= s, zoom.intrinsics.fy *= s;
        zoom.intrinsics.cx = (cam.intrinsics.cx - box.x + 0.5) * s - 0.5;
        zoom.intrinsics.cy = (cam.intrinsics.cy - box.y + 0.5) * s - 0.5;
        zoom.intrinsics.width = out.width, zoom.intrinsics.height = out.height;
        RenderOptions ro;
        ro.metresPerUnit = mpu;
        ro.lights = {DirectionalLight{Eigen::Vector3d(-0.25, -0.75, -0.6), 0.8}};  // raking from above: furrows show
        ro.background = cv::Vec3b(48, 44, 40);
        if (w.blender && rig.neutral.hasUvs()) {
            ro.heightMap = w.blender->blend(wrinkleMapWeights(rig, w.maps, r.weights));  // Eq. 3 on the maps
            ro.heightDisplacesDepth = false;
        }
        right = render(rig.neutral, r.vertices, zoom, ro).rgb;
    }
    const std::string label = trackStatusString(r.status) + (w.blender ? "  (wrinkles: " + w.describe() + ")" : "");
    cv::putText(right, label, {10, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, r.tracked ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 2);
    cv::Mat both;
    cv::hconcat(left, right, both);
    return both;
}

}  // namespace wrinkle::cli
