// wrinkle-extract: turn one detailed face scan into an exemplar set (paper 3.1).
// Thin CLI: flags -> ExemplarExtractOptions, extractExemplars(), save, report.
#include <filesystem>
#include <iostream>

#include "cli_common.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/exemplar/exemplar_extract.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;

namespace {
ExemplarCrop parseCrop(const std::string& text, bool uv, const std::string& flag) {
    // [name=]a,b,c,d
    ExemplarCrop c;
    std::string body = text;
    if (const auto eq = text.find('='); eq != std::string::npos) {
        c.name = text.substr(0, eq);
        body = text.substr(eq + 1);
    } else {
        c.name = uv ? "cropuv" : "crop";
    }
    const auto v = cli::parseNumberList(body, flag);
    if (v.size() != 4) throw InvalidInputError(flag + ": expected 4 numbers, got '" + body + "'");
    c.inUv = uv;
    if (uv) {  // u0,v0,u1,v1
        if (!(v[2] > v[0] && v[3] > v[1])) throw InvalidInputError(flag + ": need u0 < u1 and v0 < v1");
        c.rect = cv::Rect2d(v[0], v[1], v[2] - v[0], v[3] - v[1]);
    } else {  // x,y,w,h
        if (!(v[2] > 0 && v[3] > 0)) throw InvalidInputError(flag + ": width and height must be positive");
        c.rect = cv::Rect2d(v[0], v[1], v[2], v[3]);
    }
    return c;
}
}  // namespace

int main(int argc, char** argv) {
    return cli::runTool("wrinkle-extract", [&] {
        CLI::App app{
            "wrinkle-extract: build an exemplar set (gradient G_e + height H_e pairs, Li et al. 2014 section 3.1)\n"
            "from one detailed face scan M_e and its texture T_e. Heights are the signed distance of M_e over a\n"
            "smooth face along its normal (mm), baked into UV space; gradients are Sobel/8 of T_e's luminance.\n"
            "Smooth face: --smooth (as is), --neutral (registered onto M_e, cluster-rigid), --displacement\n"
            "(M_e is a base mesh + displacement map, heights = high-passed map), or none (Laplacian smoothing).\n"
            "Output: DIR/manifest.json, one EXR per exemplar (gx, gy, h, mask), DIR/uv_height.exr, DIR/preview.png.\n"
            "Exit codes: 0 ok, 2 bad flags or input, 3 unreadable/unwritable file, 1 other failure."};
        app.set_version_flag("--version", WRINKLE_VERSION_STRING);
        std::string mesh, texture, smooth, neutral, displacement, normalMap, out, units = "unknown";
        std::vector<std::string> crops, cropsUv;
        std::string rotations = "0,30,60,90,120,150";
        ExemplarExtractOptions o;
        bool preview = false;
        int previewHeight = 160;
        app.add_option("--mesh", mesh, "detail mesh M_e with UVs (.obj/.ply/.off), or the base mesh with --displacement")
            ->required()->check(CLI::ExistingFile);
        app.add_option("--texture", texture, "colour texture T_e in the mesh's UV layout (PNG/JPG)")
            ->required()->check(CLI::ExistingFile);
        auto* sm = app.add_option("--smooth", smooth, "smooth face (same units; same connectivity is fastest), used as is")
                       ->check(CLI::ExistingFile);
        auto* ne = app.add_option("--neutral", neutral, "smooth neutral face to register onto M_e (cluster-rigid, paper 3.1)")
                       ->check(CLI::ExistingFile);
        auto* di = app.add_option("--displacement", displacement,
                                  "displacement map in the mesh's UV layout (detail = base + d * normal); needs --disp-scale or --disp-normal-map")
                       ->check(CLI::ExistingFile);
        sm->excludes(ne)->excludes(di);
        ne->excludes(di);
        app.add_option("--disp-scale", o.displacement.scaleMm,
                       "displacement: millimetres per map unit, the map read as [0,1] (8-bit value / 255)")
            ->check(CLI::PositiveNumber);
        app.add_option("--disp-normal-map", normalMap,
                       "displacement: tangent-space normal map of the same detail; without --disp-scale the scale is "
                       "fitted from it (slope of the map vs. slope of the normals)")
            ->check(CLI::ExistingFile);
        app.add_option("--disp-highpass", o.displacement.highPassMm,
                       "displacement: high-pass Gaussian sigma in mm on the skin; the zero level becomes the local mean "
                       "(0 = no high-pass, subtract --disp-zero)")
            ->capture_default_str()->check(CLI::NonNegativeNumber);
        app.add_option("--disp-zero", o.displacement.zeroLevel,
                       "displacement: map value in [0,1] of zero displacement when --disp-highpass 0 (< 0 = median)")
            ->capture_default_str();
        app.add_option("--units", units, "mesh units: mm, cm or m (files carry none)")->capture_default_str();
        app.add_option("--mm-per-unit", o.mmPerUnit, "millimetres per mesh unit (overrides --units)")
            ->check(CLI::PositiveNumber);
        app.add_option("--resolution", o.resolution, "UV bake resolution (texels per side)")->capture_default_str()
            ->check(CLI::Range(16, kMaxImageSide));
        app.add_option("--crop", crops, "crop in bake pixels [name=]x,y,w,h (x right, y down; repeatable)");
        app.add_option("--crop-uv", cropsUv, "crop in UV [name=]u0,v0,u1,v1 (v up; repeatable)");
        app.add_option("--auto-crop-mm", o.autoCropWidthMm, "width of the automatic crop in mm (no --crop given)")
            ->capture_default_str()->check(CLI::PositiveNumber);
        app.add_option("--auto-crop-height-mm", o.autoCropHeightMm, "height of the automatic crop in mm")
            ->capture_default_str()->check(CLI::PositiveNumber);
        app.add_option("--rotations", rotations, "rotation angles in degrees, counter-clockwise")->capture_default_str();
        app.add_option("--mm-per-pixel", o.targetMmPerPixel,
                       "resample exemplars to this pitch (0 = the crop's native pitch, anisotropy removed)")
            ->capture_default_str()->check(CLI::NonNegativeNumber);
        app.add_option("--smooth-scale-mm", o.smoothScaleMm,
                       "no smooth face given: Laplacian smoothing scale in mm (wider than wrinkles, narrower than the face)")
            ->capture_default_str()->check(CLI::PositiveNumber);
        app.add_option("--clusters", o.registration.clusters, "--neutral: number of rigid clusters")
            ->capture_default_str()->check(CLI::PositiveNumber);
        app.add_option("--reg-smoothness", o.registration.smoothness, "--neutral: neighbouring-cluster smoothness weight")
            ->capture_default_str()->check(CLI::NonNegativeNumber);
        app.add_option("--reg-iterations", o.registration.iterations, "--neutral: Gauss-Newton iterations")
            ->capture_default_str()->check(CLI::NonNegativeNumber);
        app.add_option("--lambda", o.lambdaHint, "lambda hint stored in the manifest (paper Eq. 1)")->capture_default_str();
        app.add_option("--threads", o.threads, "worker threads (0 = all cores)")->capture_default_str();
        app.add_option("--out", out, "output folder for the exemplar set")->required();
        app.add_flag("--preview", preview, "also write preview.png (height colour map beside the texture crop)");
        app.add_option("--preview-height", previewHeight, "height of each preview tile in pixels")
            ->capture_default_str()->check(CLI::Range(32, 4096));
        wrinkle::cli::parse(app, argc, argv);

        o.rotationsDeg = cli::parseNumberList(rotations, "--rotations");
        for (const auto& c : crops) o.crops.push_back(parseCrop(c, false, "--crop"));
        for (const auto& c : cropsUv) o.crops.push_back(parseCrop(c, true, "--crop-uv"));
        if (!displacement.empty() && !(o.displacement.scaleMm > 0) && normalMap.empty())
            throw InvalidInputError("--displacement needs --disp-scale (mm per map unit) or --disp-normal-map");
        if (o.mmPerUnit <= 0 && units == "unknown")
            throw InvalidInputError("mesh units unknown: give --units mm|cm|m or --mm-per-unit");

        const auto progress = cli::terminalProgress();
        ExemplarSource src;
        src.detail = cli::readMeshNoted("wrinkle-extract", mesh, units);
        src.texture = readColorImage(texture);
        src.provenance = {{"mesh", mesh}, {"texture", texture}};
        if (!smooth.empty()) {
            src.smooth = cli::readMeshNoted("wrinkle-extract", smooth, units);
            src.provenance["smooth"] = smooth;
        }
        if (!neutral.empty()) {
            src.neutral = cli::readMeshNoted("wrinkle-extract", neutral, units);
            src.provenance["neutral"] = neutral;
        }
        if (!displacement.empty()) {
            src.displacement = readImageUnchanged(displacement);
            src.provenance["displacement"] = displacement;
        }
        if (!normalMap.empty()) {
            src.normalMap = readColorImage(normalMap);
            src.provenance["normalMap"] = normalMap;
        }
        ExemplarExtractResult r = extractExemplars(src, o, progress);
        saveExemplarOutput(r, out, preview, previewHeight);
        std::cout << r.report() << "\n";
        if (r.route == SmoothRoute::Registered) std::cout << r.registration.report() << "\n";
        if (r.scaleFit.samples > 0) std::cout << r.scaleFit.report() << "\n";
        for (const auto& e : r.set.exemplars)
            std::cout << "  " << e.name << ": " << e.width() << "x" << e.height() << " px, " << e.mmPerPixel
                      << " mm/px, h [" << e.meta.value("hMinMm", 0.0) << ", " << e.meta.value("hMaxMm", 0.0) << "] mm\n";
        std::cout << "wrote " << out << "/manifest.json" << (preview ? " and preview.png" : "") << "\n";
        return 0;
    });
}
