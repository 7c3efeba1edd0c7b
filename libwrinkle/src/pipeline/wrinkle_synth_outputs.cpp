// Files of the wrinkle-synth pipeline: staged, then moved into place together.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include "wrinkle/detect/regions_io.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/render/height_colours.hpp"
#include "wrinkle/render/preview.hpp"
#include "wrinkle/render/renderer.hpp"
#include "wrinkle/wrinklemap/wrinkle_map_io.hpp"

namespace wrinkle {

namespace fs = std::filesystem;

namespace {

cv::Mat label(cv::Mat img, const std::string& text) {
    cv::putText(img, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
    cv::putText(img, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    return img;
}

/// The close-up window: centred on the largest user box (the person said "wrinkles
/// here"), else on the region with the most kept-line pixels, at
/// least 0.3 face widths (or a third of the image without landmarks) and 1.6x the
/// region, clipped to the image. Empty when there is no region.
cv::Rect closeUpBox(const WrinkleSynthResult& r, cv::Size image) {
    const DetectedRegion* best = nullptr;
    for (const auto& g : r.detect.regions)
        if (g.source == "user" && (!best || g.box.area() > best->box.area())) best = &g;
    if (!best)
        for (const auto& g : r.detect.regions)
            if (!best || g.pixels > best->pixels) best = &g;
    if (!best || best->box.area() == 0) return {};
    const double face = r.detect.landmarks.found() ? r.detect.landmarks.faceWidth() : image.width / 3.0;
    const double side = std::max({0.3 * face, 1.6 * best->box.width, 1.6 * best->box.height, 16.0});
    const cv::Point2d c(best->box.x + best->box.width / 2.0, best->box.y + best->box.height / 2.0);
    const cv::Rect box(int(std::lround(c.x - side / 2)), int(std::lround(c.y - side / 2)), int(std::lround(side)),
                       int(std::lround(side)));
    return box & cv::Rect(0, 0, image.width, image.height);
}

/// Camera mapping: the close-up window rendered at `scale` x the photo's resolution
/// (the camera's intrinsics cropped and scaled) under a raking light from above, which
/// shows furrows a tenth of a millimetre deep that the face-sized views are too coarse
/// to show (a portrait's pixel is about 0.5 mm of skin). Two rows: the photo and the
/// synthesized height; the mesh before and after, same light.
cv::Mat makeCloseUp(const WrinkleSynthResult& r, const WrinkleSynthInput& in, int width, cv::Rect box,
                    const std::string& what) {
    if (box.area() == 0 || r.heightMm.empty()) return {};
    // tiles of the window's own shape, `tile` wide (no padding beside a tall face window),
    // at most 1.6 tiles tall (a taller window is scaled to that height and padded at the side)
    const int tile = width / 2;
    const double scale = std::min(double(tile) / box.width, 1.6 * tile / box.height);
    Camera cam = in.mapping.camera;
    Intrinsics& k = cam.intrinsics;
    k.fx *= scale;
    k.fy *= scale;
    k.cx = (k.cx - box.x) * scale + (scale - 1.0) / 2.0;  // pixel centres stay pixel centres
    k.cy = (k.cy - box.y) * scale + (scale - 1.0) / 2.0;
    k.width = std::max(1, int(std::lround(box.width * scale)));
    k.height = std::max(1, int(std::lround(box.height * scale)));
    RenderOptions ro;
    ro.metresPerUnit = r.displace.mmPerUnit / 1000.0;
    ro.specular = 0.02;
    ro.ambient = 0.25;
    ro.lights = {DirectionalLight{Eigen::Vector3d(-0.25, -0.8, -0.55), 0.8}};
    const RenderResult b = render(in.mesh, cam, ro);
    const RenderResult a = render(r.displace.mesh, cam, ro);
    const cv::Size sz(k.width, k.height);
    cv::Mat photo = in.image(box).clone();
    if (photo.channels() == 1) cv::cvtColor(photo, photo, cv::COLOR_GRAY2BGR);
    cv::resize(photo, photo, sz, 0, 0, cv::INTER_CUBIC);
    double lo = 0, hi = 0;
    cv::minMaxLoc(r.heightMm(box), &lo, &hi);
    const double span = hi - lo;
    const double range = std::max({std::abs(lo), std::abs(hi), 1e-3});
    cv::Mat height;
    cv::resize(heightColours(r.heightMm(box), range), height, sz, 0, 0, cv::INTER_NEAREST);
    char heightText[64];
    std::snprintf(heightText, sizeof heightText, "height, +-%.2f mm (span %.2f)", range, span);
    auto pad = [&](const cv::Mat& m) {  // to tile x the window's height (a window capped in height is narrower)
        cv::Mat t(k.height, tile, CV_8UC3, cv::Scalar(36, 30, 28));
        const cv::Rect part(0, 0, std::min(m.cols, tile), std::min(m.rows, k.height));
        m(part).copyTo(t(part));
        return t;
    };
    cv::Mat top, bottom, out;
    cv::hconcat(std::vector<cv::Mat>{label(pad(photo), "photo, " + what), label(pad(height), heightText)}, top);
    cv::hconcat(std::vector<cv::Mat>{label(pad(b.rgb), "before, raking light, " + what),
                                     label(pad(a.rgb), "after, raking light, " + what)},
                bottom);
    cv::vconcat(top, bottom, out);
    return out;
}

/// Before / after renders (same light, same view): modelling-frame views, and for a
/// camera mapping the capture view beside the photo, cropped to the face, then the whole
/// face at face scale and a close-up of the strongest region (makeCloseUp: photo, height
/// colour map, before and after under a raking light).
cv::Mat makePreview(const WrinkleSynthResult& r, const WrinkleSynthInput& in) {
    PreviewOptions po;
    po.title = "before";
    cv::Mat before = renderPreview(in.mesh, po);
    po.title = "after (wrinkled)";
    cv::Mat after = renderPreview(r.displace.mesh, po);
    cv::Mat out;
    cv::vconcat(before, after, out);
    if (in.mapping.space != HeightSpace::Image) return out;
    RenderOptions ro;
    ro.metresPerUnit = r.displace.mmPerUnit / 1000.0;
    ro.specular = 0.02;
    const RenderResult b = render(in.mesh, in.mapping.camera, ro);
    const RenderResult a = render(r.displace.mesh, in.mapping.camera, ro);
    cv::Rect box = b.mask.empty() || cv::countNonZero(b.mask) == 0 ? cv::Rect(0, 0, in.image.cols, in.image.rows)
                                                                   : cv::boundingRect(b.mask);
    cv::Mat photo = in.image.type() == CV_8UC3 ? in.image : cv::Mat();
    if (photo.empty()) cv::cvtColor(in.image, photo, cv::COLOR_GRAY2BGR);
    std::vector<cv::Mat> tiles{label(photo(box).clone(), "photo"), label(b.rgb(box).clone(), "before"),
                               label(a.rgb(box).clone(), "after")};
    cv::Mat row;
    cv::hconcat(tiles, row);
    const double s = double(out.cols) / row.cols;
    cv::resize(row, row, cv::Size(out.cols, std::max(1, int(std::lround(row.rows * s)))), 0, 0,
               s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    cv::Mat all;  // not in place: vconcat would release `out` while reading it
    cv::vconcat(out, row, all);
    // the whole face at face scale: the face's box (landmarks, else the mesh) rendered at
    // the preview's width (about 1.5-3x the photo's pixels) under the raking light, beside
    // the photo and the height map of the same window
    cv::Rect faceBox = box;
    if (r.detect.landmarks.found()) {
        const cv::Rect lmBox = cv::boundingRect(r.detect.landmarks.points);
        const int grow = lmBox.width / 6;  // the forehead above the brows, a margin at the sides
        faceBox = cv::Rect(lmBox.x - grow, lmBox.y - lmBox.height / 2, lmBox.width + 2 * grow, lmBox.height * 3 / 2 + grow) &
                  cv::Rect(0, 0, in.image.cols, in.image.rows);
    }
    std::vector<cv::Mat> parts{all};
    const cv::Mat face = makeCloseUp(r, in, all.cols, faceBox, "face");
    if (!face.empty()) parts.push_back(face);
    const cv::Mat close = makeCloseUp(r, in, all.cols, closeUpBox(r, in.image.size()), "close-up");
    if (!close.empty()) parts.push_back(close);
    cv::Mat withCloseUps;
    cv::vconcat(parts, withCloseUps);
    return withCloseUps;
}

nlohmann::json reportJson(const WrinkleSynthResult& r, const WrinkleSynthInput& in) {
    nlohmann::json j;
    j["provenance"] = provenance("wrinkle-synth run");
    j["input"] = in.name;
    j["mapping"] = in.mapping.space == HeightSpace::Image ? "camera" : "uv";
    if (in.mapping.space == HeightSpace::Image) j["camera"] = toJson(in.mapping.camera);  // e.g. a fitted one
    if (in.faceFit) {
        const FaceFit& f = *in.faceFit;
        nlohmann::json expr = nlohmann::json::object();
        for (int i = 0; i < f.expression.size(); ++i)
            if (f.expression[i] > 0.01) expr[f.person.names[size_t(i)]] = f.expression[i];
        j["face_fit"] = {{"landmark_rms_px", f.rmsPx},
                         {"inner_landmark_rms_px", f.rmsInnerPx},
                         {"mean_face_rigid_rms_px", f.initialRmsPx},
                         {"focal_px", f.camera.intrinsics.fx},
                         {"identity", std::vector<double>(f.identity.data(), f.identity.data() + f.identity.size())},
                         {"identity_prior_std", f.identitySigma},
                         {"landmark_noise_px", f.landmarkNoisePx},
                         {"expressions", expr},
                         {"iterations", f.iterations},
                         {"seconds", f.seconds},
                         {"report", f.report()}};
    }
    {
        const nlohmann::json lm = toJson(r.detect.landmarks);
        j["faces_found"] = lm["faces_found"];
        if (lm.contains("faces")) j["faces"] = lm["faces"];  // every face the detector saw, with its box
    }
    j["regions"] = r.detect.regions.size();
    j["mm_per_pixel"] = r.mmPerPixel;
    j["relit_sets"] = r.relitSets;
    if (!r.light.method.empty())
        j["light"] = {{"method", r.light.method},
                      {"direction", {r.light.light.direction.x(), r.light.light.direction.y(), r.light.light.direction.z()}},
                      {"ambient", r.light.light.ambient}};
    nlohmann::json regs = nlohmann::json::array();
    for (const auto& g : r.regions)
        regs.push_back({{"box", {g.box.x, g.box.y, g.box.width, g.box.height}},
                        {"relit", g.relit},
                        {"tangent_plane", g.flattened},
                        {"foreshortening", g.foreshortening},
                        {"light", {g.light.direction.x(), g.light.direction.y(), g.light.direction.z()}},
                        {"seconds", g.seconds},
                        {"report", g.report}});
    j["synthesis"] = regs;
    nlohmann::json scales = nlohmann::json::array();
    for (const auto& h : r.heightScales)
        scales.push_back({{"box", {h.box.x, h.box.y, h.box.width, h.box.height}},
                          {"estimated", h.scale.estimated},
                          {"shared", h.scale.shared},
                          {"scale", h.scale.scale},
                          {"at_bound", h.scale.bounded},
                          {"unbounded_scale", h.scale.unbounded},
                          {"photo_contrast", h.scale.photoContrast},
                          {"predicted_contrast", h.scale.heightContrast},
                          {"correlation", h.scale.correlation},
                          {"pixels", h.scale.pixels}});
    j["height_from_shading"] = scales;
    {
        double lo = 0, hi = 0;
        if (!r.heightMm.empty()) cv::minMaxLoc(r.heightMm, &lo, &hi);
        j["height_mm"] = {{"min", lo}, {"max", hi}, {"span", hi - lo}};
    }
    const auto& d = r.displace;
    j["displace"] = {{"vertices", d.mesh.numVertices()},       {"input_vertices", d.inputVertices},
                     {"added_vertices", d.addedVertices},      {"refine_iterations", d.refineIterations},
                     {"displaced_vertices", d.displacedVertices}, {"occluded_vertices", d.occludedVertices},
                     {"max_height_mm", d.maxHeightMm},         {"max_displacement_mm", d.maxDisplacementMm},
                     {"max_outside_mm", d.maxOutsideMm},       {"smooth_max_change_mm", d.smoothMaxChangeMm},
                     {"smooth_mean_change_mm", d.smoothMeanChangeMm}, {"roughness_before_mm", d.roughnessBeforeMm},
                     {"roughness_after_mm", d.roughnessAfterMm}, {"report", d.report()}};
    j["seconds"] = {{"landmarks", r.secondsLandmarks}, {"detect", r.secondsDetect}, {"light", r.secondsLight},
                    {"synth", r.secondsSynth},         {"depth_scale", r.secondsDepthScale}, {"displace", r.secondsDisplace}, {"total", r.seconds}};
    return j;
}

}  // namespace

namespace {

/// Removes ".staging-PID-N" folders left in `folder` by a process that is gone
/// (killed mid-save, e.g. a second Ctrl-C); a live process's stage is left alone.
void removeStaleStages(const fs::path& folder) {
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string n = it->path().filename().string();
        if (n.rfind(".staging-", 0) != 0) continue;
        const long pid = std::strtol(n.c_str() + 9, nullptr, 10);
        if (pid <= 0) continue;
        if (pid != long(::getpid()) && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) {
            std::error_code rc;
            fs::remove_all(it->path(), rc);
        }
    }
}

}  // namespace

bool wrinkleSynthOutputsComplete(const std::string& folder, const std::string& inputName) {
    std::error_code ec;
    const fs::path report = fs::path(folder) / "report.json";
    if (!fs::is_regular_file(report, ec)) return false;
    try {
        const nlohmann::json j = readJson(report.string());
        if (!j.is_object() || !j.contains("input")) return false;
        return inputName.empty() || (j["input"].is_string() && j["input"].get<std::string>() == inputName);
    } catch (const std::exception&) {
        return false;
    }
}

std::vector<std::string> saveWrinkleSynthOutputs(const WrinkleSynthResult& r, const WrinkleSynthInput& in,
                                                 const std::string& folder, const WrinkleSynthOutputOptions& o) {
    if (o.meshFormat != "obj" && o.meshFormat != "ply")
        throw InvalidInputError("mesh format must be obj or ply, got '" + o.meshFormat + "'");
    std::error_code ec0;
    const bool existed = fs::exists(folder, ec0);
    ensureDirectory(folder);
    removeStaleStages(folder);
    static std::atomic<int> counter{0};
    const fs::path stage = fs::path(folder) / (".staging-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::vector<std::string> names, moved;
    try {
        ensureDirectory(stage.string());
        auto add = [&](const std::string& name) {
            names.push_back(name);
            return (stage / name).string();
        };
        writeMesh(add("wrinkled." + o.meshFormat), r.displace.mesh);
        if (in.faceFit) writeMesh(add("fitted." + o.meshFormat), in.mesh);
        ExrImage exr;
        exr.add("h", r.heightMm);
        cv::Mat m;
        (r.detect.wrinkleMask.empty() ? cv::Mat::zeros(r.heightMm.size(), CV_8U) : r.detect.wrinkleMask).convertTo(m, CV_32F, 1.0 / 255.0);
        exr.add("mask", m);
        writeExr(add("height.exr"), exr);
        if (o.wrinkleMap && r.displace.mesh.hasUvs() && in.mesh.hasUvs() && in.mesh.units != "unknown" &&
            r.displace.displacementMm.size() == r.displace.mesh.numVertices()) {
            // The wrinkles in the mesh's UV space (wrinklemap/wrinkle_map.hpp), for animation.
            std::vector<cv::Rect> boxes;
            for (const auto& g : r.detect.regions) boxes.push_back(g.box);
            WrinkleMap map = bakeWrinkleMap(r.displace, boxes, wrinkleMapSide(in.mesh, o.mapOptions), o.mapOptions);
            map.name = "wrinkle_map";
            const WrinkleMapFiles f = writeWrinkleMap(stage.string(), "wrinkle_map", map, &in.mesh);
            names.push_back(f.displacement);
            names.push_back(f.normal);
        }
        writeRegionsJson(add("regions.json"), r.detect, "wrinkle-synth run");
        writeImage(add("overlay.png"), drawDetectOverlay(in.image, r.detect));
        if (o.preview) writeImage(add("preview.png"), makePreview(r, in));
        writeJson(add("report.json"), reportJson(r, in));
        // report.json is the completion marker: an older one goes first, the new one moves in last.
        fs::remove(fs::path(folder) / "report.json");
        // Optional outputs of an earlier run into this folder that this run does not write
        // (no face fit, no UVs) would sit beside a report that does not describe them.
        for (const char* n : {"fitted.obj", "fitted.ply", "wrinkle_map.exr", "wrinkle_map_normal.png"})
            if (std::find(names.begin(), names.end(), n) == names.end()) fs::remove(fs::path(folder) / n);
        for (const auto& n : names) {
            fs::rename(stage / n, fs::path(folder) / n);
            moved.push_back(n);
        }
        fs::remove_all(stage);
    } catch (...) {
        std::error_code ec;
        fs::remove_all(stage, ec);
        if (moved.size() < names.size())  // half moved: take the new files out again
            for (const auto& n : moved) fs::remove(fs::path(folder) / n, ec);
        if (!existed) fs::remove(folder, ec);  // only removes it when empty
        // messages name the file as it would have been, not its staging name
        auto named = [&](std::string m) {
            const std::string from = stage.string(), to = fs::path(folder).string();
            for (size_t at = m.find(from); at != std::string::npos; at = m.find(from, at + to.size())) m.replace(at, from.size(), to);
            return m;
        };
        try {
            throw;
        } catch (const fs::filesystem_error& e) {
            throw IoError(fileMessage(folder, std::string("cannot write outputs: ") + e.what()));
        } catch (const IoError& e) {
            throw IoError(named(e.what()));
        } catch (const InvalidInputError& e) {
            throw InvalidInputError(named(e.what()));
        }
    }
    return names;
}

}  // namespace wrinkle
