// Files of the wrinkle-synth pipeline: staged, then moved into place together.
#include <atomic>
#include <cerrno>
#include <csignal>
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
#include "wrinkle/render/preview.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle {

namespace fs = std::filesystem;

namespace {

cv::Mat label(cv::Mat img, const std::string& text) {
    cv::putText(img, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
    cv::putText(img, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    return img;
}

/// Before / after renders (same light, same view): modelling-frame views, and for a
/// camera mapping the capture view beside the photo, cropped to the face.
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
    return all;
}

nlohmann::json reportJson(const WrinkleSynthResult& r, const WrinkleSynthInput& in) {
    nlohmann::json j;
    j["provenance"] = provenance("wrinkle-synth run");
    j["input"] = in.name;
    j["mapping"] = in.mapping.space == HeightSpace::Image ? "camera" : "uv";
    if (in.mapping.space == HeightSpace::Image) j["camera"] = toJson(in.mapping.camera);  // e.g. a fitted one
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
    const auto& d = r.displace;
    j["displace"] = {{"vertices", d.mesh.numVertices()},       {"input_vertices", d.inputVertices},
                     {"added_vertices", d.addedVertices},      {"refine_iterations", d.refineIterations},
                     {"displaced_vertices", d.displacedVertices}, {"occluded_vertices", d.occludedVertices},
                     {"max_height_mm", d.maxHeightMm},         {"max_displacement_mm", d.maxDisplacementMm},
                     {"max_outside_mm", d.maxOutsideMm},       {"smooth_max_change_mm", d.smoothMaxChangeMm},
                     {"smooth_mean_change_mm", d.smoothMeanChangeMm}, {"roughness_before_mm", d.roughnessBeforeMm},
                     {"roughness_after_mm", d.roughnessAfterMm}, {"report", d.report()}};
    j["seconds"] = {{"landmarks", r.secondsLandmarks}, {"detect", r.secondsDetect}, {"light", r.secondsLight},
                    {"synth", r.secondsSynth},         {"displace", r.secondsDisplace}, {"total", r.seconds}};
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
        ExrImage exr;
        exr.add("h", r.heightMm);
        cv::Mat m;
        (r.detect.wrinkleMask.empty() ? cv::Mat::zeros(r.heightMm.size(), CV_8U) : r.detect.wrinkleMask).convertTo(m, CV_32F, 1.0 / 255.0);
        exr.add("mask", m);
        writeExr(add("height.exr"), exr);
        writeRegionsJson(add("regions.json"), r.detect, "wrinkle-synth run");
        writeImage(add("overlay.png"), drawDetectOverlay(in.image, r.detect));
        if (o.preview) writeImage(add("preview.png"), makePreview(r, in));
        writeJson(add("report.json"), reportJson(r, in));
        // report.json is the completion marker: an older one goes first, the new one moves in last.
        fs::remove(fs::path(folder) / "report.json");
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
