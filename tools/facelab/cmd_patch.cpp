// facelab patch: a flat skin patch with known wrinkles (synthesis benchmark case).
#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "wrinkle/facelab/skin_patch.hpp"
#include "wrinkle/facelab/skin_scan.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/synth/gradient_kind.hpp"

namespace wrinkle::cli {

namespace {
std::string formatMmPerPixel(double mm) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", mm);
    return buf;
}
}  // namespace

void addPatchCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("patch", "flat skin patch: height.exr (h), gradient.exr (gx, gy), photo.png, truth.json");
    auto out = std::make_shared<std::string>();
    auto o = std::make_shared<SkinPatchOptions>();
    auto azimuth = std::make_shared<double>(-90.0), elevation = std::make_shared<double>(45.0);
    auto scan = std::make_shared<bool>(false);
    cmd->add_option("-o,--out", *out, "output folder")->required();
    cmd->add_option("--size", o->size, "pixels")->capture_default_str();
    cmd->add_option("--mm-per-pixel", o->mmPerPixel)->capture_default_str();
    cmd->add_option("--wrinkles", o->wrinkles, "number of furrows")->capture_default_str();
    cmd->add_option("--orientation", o->orientationDeg, "main furrow direction, degrees (0 = horizontal)")->capture_default_str();
    cmd->add_option("--jitter", o->orientationJitterDeg, "per-furrow deviation, degrees (>= 90: any)")->capture_default_str();
    cmd->add_option("--light-azimuth", *azimuth, "light direction in the image plane, degrees (0 = from the right, -90 = from the top)")
        ->capture_default_str();
    cmd->add_option("--light-elevation", *elevation, "light elevation above the skin, degrees")->capture_default_str();
    cmd->add_option("--exposure", o->exposure)->capture_default_str();
    cmd->add_option("--noise", o->photoNoiseSigma, "photo noise, 8-bit levels")->capture_default_str();
    cmd->add_option("--seed", o->seed)->capture_default_str();
    cmd->add_flag("--scan", *scan,
                  "also write the patch as a wrinkled scan for wrinkle-extract: scan.obj (M_e, mm; texture photo.png) "
                  "and smooth.obj (the same sheet without wrinkles)");
    cmd->callback([=, &exitCode] {
        const double az = *azimuth * M_PI / 180.0, el = *elevation * M_PI / 180.0;
        o->towardLight = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const SkinPatch p = makeSkinPatch(*o);
        ensureDirectory(*out);
        ExrImage h;
        h.add("h", p.heightMm);
        writeExr(*out + "/height.exr", h);
        std::vector<cv::Mat> g;
        cv::split(p.gradient, g);
        ExrImage ge;
        ge.add("gx", g[0]);
        ge.add("gy", g[1]);
        // the patch's gradient is a slope (central differences / (2 * pitch), mm per mm): declared
        // with its pitch so that wrinkle-synth synth takes it as it is (synth/gradient_kind.hpp)
        ge.attributes[kGradientKindAttribute] = toString(GradientKind::SlopeCentral);
        ge.attributes[kMmPerPixelAttribute] = formatMmPerPixel(p.mmPerPixel);
        writeExr(*out + "/gradient.exr", ge);
        writeImage(*out + "/photo.png", p.photo);
        writeImage(*out + "/mask.png", p.mask);
        nlohmann::json j;
        j["mmPerPixel"] = p.mmPerPixel;
        j["towardLight"] = {o->towardLight.x(), o->towardLight.y(), o->towardLight.z()};
        j["ambient"] = o->ambient;
        j["diffuse"] = o->diffuse;
        j["exposure"] = o->exposure;
        j["seed"] = o->seed;
        j["wrinkles"] = nlohmann::json::array();
        for (const auto& w : p.wrinkles) {
            nlohmann::json line = nlohmann::json::array();
            for (const auto& q : w.polyline) line.push_back({q.x(), q.y()});
            j["wrinkles"].push_back({{"depthMm", w.depthMm}, {"widthMm", w.widthMm}, {"lengthMm", w.lengthMm},
                                     {"box", {w.box.x, w.box.y, w.box.width, w.box.height}}, {"polyline", line}});
        }
        j["provenance"] = provenance("facelab patch");
        writeJson(*out + "/truth.json", j);
        if (*scan) {
            const SkinScan sc = makeSkinScan(p);
            writeMesh(*out + "/scan.obj", sc.detail);
            writeMesh(*out + "/smooth.obj", sc.smooth);
        }
        // Preview: photo beside the height (grey, deepest furrow black).
        double lo, hi;
        cv::minMaxLoc(p.heightMm, &lo, &hi);
        cv::Mat grey;
        p.heightMm.convertTo(grey, CV_8U, 255.0 / std::max(hi - lo, 1e-9), -255.0 * lo / std::max(hi - lo, 1e-9));
        cv::Mat grey3, both;
        cv::merge(std::vector<cv::Mat>{grey, grey, grey}, grey3);
        cv::hconcat(p.photo, grey3, both);
        writeImage(*out + "/preview.png", both);
        std::cout << p.report() << " -> " << *out << "\n";
        exitCode = 0;
    });
}

}  // namespace wrinkle::cli
