// wrinkle-synth detect: salient wrinkle regions in a face photo (paper 3.2).
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/detect/regions_io.hpp"
#include "wrinkle/detect/wrinkle_regions.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

namespace wrinkle::cli {

namespace {

struct DetectFlags {
    std::string image, out, model = defaultLandmarkModelPath(), landmarksJson, boxesJson, excludeMask;
    std::string mesh, camera, landmarkVertices, units = "mm";
    std::vector<std::string> boxes;
    DetectOptions options;
    bool wholeImage = false;
    int face = 0;
};

int runDetect(const DetectFlags& f) {
    const cv::Mat image = readColorImage(f.image);
    DetectOptions o = f.options;
    o.restrictToFace = !f.wholeImage;
    for (const auto& b : f.boxes) o.userBoxes.push_back(parseBox(b, "--box"));
    if (!f.boxesJson.empty())
        for (const auto& b : readUserBoxes(f.boxesJson)) o.userBoxes.push_back(b);
    if (!f.excludeMask.empty()) {
        o.excludeMask = readGrayImage(f.excludeMask);
        if (o.excludeMask.size() != image.size())
            throw InvalidInputError(fileMessage(f.excludeMask, "exclude mask size differs from the image's"));
    }
    // Landmarks: image points from JSON, or a fitted mesh's landmark vertices seen by
    // its camera (capture path, renders dlib may not detect), or dlib on the photo.
    if (!f.landmarksJson.empty() && !f.mesh.empty())
        throw InvalidInputError("detect: give --landmarks or --mesh/--camera, not both");
    if (f.mesh.empty() != f.camera.empty())
        throw InvalidInputError("detect: --mesh and --camera go together (the mesh's landmark vertices are projected with the camera)");
    if (!f.mesh.empty() && f.landmarkVertices.empty())
        throw InvalidInputError("detect: --mesh needs --landmark-vertices (68 iBUG vertex indices of the mesh, JSON)");
    FaceLandmarks lm;
    double loadSeconds = 0;
    if (!f.landmarksJson.empty()) {
        lm = landmarksFromJson(readJson(f.landmarksJson), f.landmarksJson);
    } else if (!f.mesh.empty()) {
        FaceMesh mesh = readMesh(f.mesh, f.units);
        const Camera cam = cameraFromJson(readJson(f.camera), f.camera);
        std::vector<int> vertices = landmarkVerticesFromJson(readJson(f.landmarkVertices), f.landmarkVertices, mesh.numVertices());
        const auto& k = cam.intrinsics;
        if (k.width != image.cols || k.height != image.rows)
            throw InvalidInputError(fileMessage(f.image, "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                                             " but camera " + f.camera + " is " + std::to_string(k.width) + "x" +
                                                             std::to_string(k.height)));
        mesh.vertices *= millimetresPerUnit(mesh.units) / 1000.0;  // the camera's translation is in metres
        MeshLandmarkDetector detector(std::move(mesh), std::move(vertices), cam);
        lm = detector.detect(image);
        if (!lm.found()) throw InvalidInputError(fileMessage(f.mesh, "no landmarks from the mesh: " + lm.reason));
    } else {
        DlibLandmarkOptions lo;
        lo.modelPath = f.model;
        lo.faceIndex = f.face;
        DlibLandmarkDetector detector(lo);
        loadSeconds = detector.loadSeconds();
        lm = detector.detect(image);
        if (!lm.found() && lm.facesFound > 0)  // a --face that the photo does not have
            throw InvalidInputError(fileMessage(f.image, lm.reason));
    }
    const DetectResult r = detectWrinkleRegions(image, lm, o, terminalProgress());
    ensureDirectory(f.out);
    const std::string dir = f.out + "/";
    writeRegionsJson(dir + "regions.json", r, "wrinkle-synth detect");
    writeImage(dir + "wrinkle_mask.png", r.wrinkleMask);
    writeImage(dir + "overlay.png", drawDetectOverlay(image, r));
    writeJson(dir + "landmarks.json", toJson(r.landmarks));
    std::cout << r.landmarks.report();
    if (loadSeconds > 0) std::cout << " (model load " << loadSeconds << " s)";
    std::cout << "\n" << r.report() << "\n";
    for (size_t i = 0; i < r.landmarks.faceBoxes.size(); ++i) {
        const auto& b = r.landmarks.faceBoxes[i];
        std::cout << "  face " << i << ": box " << cvRound(b.x) << "," << cvRound(b.y) << "," << cvRound(b.width) << ","
                  << cvRound(b.height) << (int(i) == r.landmarks.faceIndex ? " (used)" : "") << "\n";
    }
    for (const auto& g : r.regions)
        std::cout << "  " << g.source << " region " << g.box.x << "," << g.box.y << "," << g.box.width << "," << g.box.height
                  << ": " << g.lines << " lines, " << g.pixels << " px, orientation " << static_cast<int>(g.orientationDeg)
                  << " deg\n";
    std::cout << "wrote " << dir << "{regions.json, wrinkle_mask.png, overlay.png, landmarks.json}\n";
    return kExitOk;
}

}  // namespace

void addDetectCommand(CLI::App& app, int& exitCode) {
    auto f = std::make_shared<DetectFlags>();
    CLI::App* sub = app.add_subcommand("detect", "Find salient wrinkle regions in a face photo (paper section 3.2)");
    sub->add_option("--image,image", f->image, "face photo (PNG/JPG)")->required();
    sub->add_option("--out,-o", f->out, "output folder: regions.json, wrinkle_mask.png, overlay.png, landmarks.json")->required();
    sub->add_option("--landmarks-model", f->model, "dlib 68-point shape predictor")->capture_default_str();
    sub->add_option("--face", f->face, "photo with several faces: which one, largest first (0 = the largest); every "
                                       "face's box is listed on stdout and in landmarks.json / regions.json")
        ->capture_default_str();
    sub->add_option("--landmarks", f->landmarksJson, "68 landmarks as JSON ({\"points\": [[x,y],...]}) instead of dlib");
    sub->add_option("--mesh", f->mesh, "fitted face mesh (OBJ, PLY, OFF): its landmark vertices, projected, instead of dlib");
    sub->add_option("--camera", f->camera, "camera JSON of the photo (with --mesh): fx, fy, cx, cy, width, height, rotation, translation (m)");
    sub->add_option("--landmark-vertices", f->landmarkVertices,
                    "68 iBUG mesh vertex indices (with --mesh): JSON array or {\"idx_to_landmark_verts\": [...]}");
    sub->add_option("--units", f->units, "mesh units: mm, cm or m")->capture_default_str();
    sub->add_option("--eps", f->options.edges.epsilon,
                    "fixed edge threshold on |g(p+1)-g(p-1)| (luminance 0..1 per px); 0 = scale-relative")->capture_default_str();
    sub->add_option("--eps-factor", f->options.edges.epsilonSpreadFactor,
                    "scale-relative epsilon = factor x 1.4826 MAD of the face's gradients")->capture_default_str();
    sub->add_option("--local-window", f->options.localWindowFace,
                    "tile size of the local epsilon, fraction of the face width (0 = one epsilon for the image)")->capture_default_str();
    sub->add_option("--min-contrast", f->options.minLineContrast,
                    "drop lines whose mean strength / epsilon is below this unless elongated (0 = off)")->capture_default_str();
    sub->add_option("--cluster-angle", f->options.clusterMaxAngleDeg,
                    "lines join a line set only when their directions differ by at most this (deg; 90 = off)")->capture_default_str();
    sub->add_option("--smooth", f->options.edges.smoothSigma, "Gaussian smoothing of the luminance (sigma, px)")->capture_default_str();
    sub->add_option("--min-length", f->options.minLineLength, "drop lines shorter than this (px); 0 = relative to the face width")->capture_default_str();
    sub->add_option("--cluster-distance", f->options.clusterDistance, "line-set distance (px); 0 = relative to the face width")->capture_default_str();
    sub->add_option("--region-margin", f->options.regionMargin, "margin around line-set boxes (px); <0 = relative")->capture_default_str();
    sub->add_option("--neighbourhood", f->options.neighbourhood, "wrinkle neighbourhood radius of the mask (px)")->capture_default_str();
    sub->add_option("--feature-margin", f->options.features.margin, "growth of brow/nose polygons (fraction of face width)")->capture_default_str();
    sub->add_option("--box", f->boxes, "user wrinkle region x,y,w,h (px; repeatable)");
    sub->add_option("--boxes", f->boxesJson, "user wrinkle regions from JSON (a regions.json works)");
    sub->add_option("--exclude-mask", f->excludeMask, "8-bit image, nonzero = never a wrinkle");
    sub->add_flag("--fill-user-boxes", f->options.fillUserBoxes, "a user box is wrinkle neighbourhood as a whole");
    sub->add_flag("--whole-image", f->wholeImage, "search the whole image, not only the landmarks' face area");
    sub->callback([f, &exitCode] { exitCode = runDetect(*f); });
}

}  // namespace wrinkle::cli
