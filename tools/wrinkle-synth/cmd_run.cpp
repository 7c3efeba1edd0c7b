// wrinkle-synth run: the whole offline stage for one photo (paper section 3):
// detect -> synthesize -> displace, or a batch of such jobs (--jobs FILE, - = stdin). A plain photo
// without a mesh: the default --mesh fit fits the face model (data/ict_face.wfm) to the photo's landmarks.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/detect/regions_io.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/model/builtin_face.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/model/face_model_io.hpp"
#include "wrinkle/model/ict_rig.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"

namespace wrinkle::cli {

namespace {

struct RunFlags {
    std::string image, mesh = "fit", camera, exemplars, regions, out, landmarks, landmarkVertices, units = "mm";
    std::string model;
    int face = 0;
    FaceFitOptions fit;
    std::string meshFormat = "obj", light = "per-region", engine = "patchmatch", weights = "uniform",
                smoothTarget = "displacement";
    std::string jobs;
    std::string fitMirrorSpread = "off";
    bool uv = false, preview = false, noRefine = false, noResume = false, landmarksMirror = true;
    int landmarksBoxJitter = 0;
    double focalPx = 0;
    std::vector<double> lightDirection;
    WrinkleSynthOptions options;
};

void addRunOptions(CLI::App& a, RunFlags& f) {
    a.add_option("--image", f.image, "face photo (camera) or texture-space photo (--uv), PNG/JPG");
    a.add_option("--mesh", f.mesh,
                 "wrinkle-free face mesh (OBJ with UVs, PLY, OFF, with --camera), or 'fit': the face model (--model) "
                 "fitted to the photo's 68 landmarks (identity, expressions, pose, focal; the camera comes with it), "
                 "or 'builtin': the model's mean face (ICT-FaceKit neutral, cm, its 68 landmark vertices; --camera "
                 "fit by default), or 'procedural': the face lab's procedural face (121x101 grid, mm)")
        ->capture_default_str();
    a.add_option("--model", f.model,
                 "face model for --mesh fit / builtin: a .wfm file or an ICT-FaceKit folder (default: ict_face.wfm "
                 "on the data search path: $WRINKLE_DEFAULTS_DIR, the source tree's data/, the install's share/wrinkle)");
    a.add_option("--face", f.face, "which face of a photo with several (0 = the largest, 1 = the next, ...); "
                                   "report.json lists every face found with its box")
        ->capture_default_str();
    a.add_option("--fit-identity-sigma", f.fit.identitySigma,
                 "--mesh fit: prior std of each identity coefficient (with --fit-identity-from-noise the first "
                 "solve's only)")
        ->capture_default_str();
    a.add_flag("--fit-identity-from-noise", f.fit.identityFromNoise,
               "--mesh fit: after the first solve, weigh the identity prior by the landmarks' noise measured from "
               "their residuals (the model's prior std 1 over that noise in units of the nominal one) instead of "
               "--fit-identity-sigma throughout");
    a.add_option("--fit-mirror-spread", f.fitMirrorSpread,
                 "--mesh fit: weigh the landmarks by their noise measured as the distance between dlib's direct and "
                 "mirrored runs (noise^2 = nominal^2 + spread^2 / 8): 'landmark' each its own, 'image' one for all "
                 "(the mean of the squared spreads), 'image-all' that noise as the landmark sigma (the outline "
                 "scales with it), 'off'; needs the mirrored run (not with --no-landmarks-mirror)")
        ->check(CLI::IsMember({"off", "landmark", "image", "image-all"}))
        ->capture_default_str();
    a.add_option("--fit-expression-sigma", f.fit.expressionSigma, "--mesh fit: prior std of each expression weight")
        ->capture_default_str();
    a.add_option("--fit-landmark-robust", f.fit.landmarkRobust,
                 "--mesh fit: robust landmark weights (IRLS): each inner landmark weighed by the Cauchy weight of its "
                 "residual, this many robust sigmas wide (2.385 = 95 % efficiency); 0 = off")
        ->capture_default_str();
    a.add_flag("!--fit-no-contour", f.fit.contour, "--mesh fit: keep the jaw landmarks on fixed vertices (no silhouette)");
    a.add_option("--fit-outline-weight", f.fit.outlineWeight,
                 "--mesh fit: weight of the face's outline in the photo (its edges matched to the model's occluding "
                 "contour, chin to forehead in front of the ears, colour edges) relative to the landmarks; 0 = off "
                 "(1 and more: a photo's hair and background edges mislead it)")
        ->capture_default_str();
    a.add_option("--fit-shading-weight", f.fit.shadingWeight,
                 "--mesh fit: weight of the photo's shading (skin inside the landmarks, one albedo, a fitted light: "
                 "each vertex's intensity against its normal's) relative to the landmarks; 0 = off")
        ->capture_default_str();
    a.add_option("--camera", f.camera,
                 "camera JSON: fx, fy, cx, cy, width, height, rotation (9), translation (3, metres); or 'fit': for a "
                 "plain photo, a camera fitted (PnP) to the photo's 68 landmarks (--landmarks, else dlib) through the "
                 "mesh's landmark vertices (--landmark-vertices, built in for --mesh builtin)");
    a.add_option("--focal", f.focalPx, "--camera fit: focal length in px (0 = 1.2 x the longer image side)")
        ->capture_default_str();
    a.add_flag("--uv", f.uv, "the photo lives in the mesh's texture space (no camera)");
    a.add_option("--exemplars", f.exemplars,
                 "exemplar set folder (manifest.json + EXRs, wrinkle-extract); default: exemplars_lps (Lee Perry-Smith "
                 "skin) on the data search path");
    a.add_option("--regions", f.regions, "user wrinkle regions JSON (boxes; a regions.json works)");
    a.add_option("--out,-o", f.out, "output folder");
    a.add_flag("--preview", f.preview, "also write preview.png (mesh before / after, same light)");
    a.add_option("--units", f.units, "mesh units: mm, cm or m")->capture_default_str();
    a.add_option("--mm-per-unit", f.options.displace.mmPerUnit, "millimetres per mesh unit (overrides --units)");
    a.add_option("--landmarks", f.landmarks, "68 image landmarks JSON (else --landmark-vertices, else dlib)");
    a.add_option("--landmark-vertices", f.landmarkVertices,
                 "68 iBUG mesh vertex indices: JSON array or {\"idx_to_landmark_verts\": [...]} (ICT vertex_indices.json)");
    a.add_option("--landmarks-model", f.options.landmarkModel, "dlib 68-point shape predictor");
    a.add_flag("--landmarks-mirror,!--no-landmarks-mirror", f.landmarksMirror,
               "dlib: run the shape predictor on the mirrored photo too and average the two (test-time augmentation; "
               "about twice the predictor's few ms; on by default: with the face fit's defaults 0.1 mm better on "
               "face-lab photo-look renders; --no-landmarks-mirror: one pass)");
    a.add_option(
         "--landmarks-box-jitter", f.landmarksBoxJitter,
         "dlib: average the shape predictor over this many more face boxes, shifted and scaled by 5 % (0 = off, "
         "at most 10)")
        ->capture_default_str();
    a.add_option("--mesh-format", f.meshFormat, "obj (keeps UVs) or ply")->capture_default_str();
    a.add_option("--light", f.light, "exemplar | global | per-region (relight exemplars in each region's frame)")
        ->capture_default_str();
    a.add_option("--light-direction", f.lightDirection,
                 "camera: the photo's light when known, X,Y,Z toward the light in the camera frame (x right, y down, "
                 "z forward; e.g. 0,-0.5,-1 = from above the camera); default: estimated from the mesh normals")
        ->delimiter(',')
        ->expected(3);
    a.add_option("--light-ambient", f.options.cameraLight.ambient, "with --light-direction: ambient share in [0, 1)")
        ->capture_default_str();
    // detection (paper 3.2)
    a.add_option("--eps-factor", f.options.detect.edges.epsilonSpreadFactor, "edge threshold factor x 1.4826 MAD")
        ->capture_default_str();
    a.add_option("--edge-smooth", f.options.detect.edges.smoothSigma,
                 "Gaussian smoothing of the luminance before edge detection (sigma, px; detect --smooth)")
        ->capture_default_str();
    a.add_option("--min-length", f.options.detect.minLineLength, "drop shorter lines (px); 0 = relative")->capture_default_str();
    a.add_option("--cluster-distance", f.options.detect.clusterDistance, "line-set distance (px); 0 = relative")
        ->capture_default_str();
    a.add_flag("--fill-user-boxes", f.options.detect.fillUserBoxes, "user boxes are wrinkle neighbourhood as a whole");
    // synthesis (paper 3.3, Eq. 1)
    a.add_option("--lambda", f.options.synth.lambda, "height weight of Eq. 1")->capture_default_str();
    a.add_option("--patch", f.options.synth.patchSize, "window side (odd)")->capture_default_str();
    a.add_option("--em-iterations", f.options.synth.emIterations, "EM iterations per level")->capture_default_str();
    a.add_option("--levels", f.options.synth.pyramidLevels, "pyramid levels")->capture_default_str();
    a.add_option("--engine", f.engine, "patchmatch | exact")->capture_default_str();
    a.add_option("--threads", f.options.synth.threads, "synthesis threads")->capture_default_str();
    a.add_option("--seed", f.options.synth.seed, "PatchMatch seed")->capture_default_str();
    a.add_option("--pitch", f.options.synth.inputMmPerPixel, "photo pitch on the skin (mm/px); 0 = from the mesh")
        ->capture_default_str();
    a.add_option("--photo-smooth", f.options.photoSmoothMm,
                 "Gaussian smoothing of the photo before its gradients, sigma in mm of skin (0 = off; real photos: "
                 "pores and JPEG noise otherwise lead the matching)")
        ->capture_default_str();
    a.add_option("--photo-along", f.options.photoAlongMm,
                 "then smooth it along its local line direction, sigma in mm of skin (0 = off): noise and stubble out, "
                 "the furrows' profiles kept")
        ->capture_default_str();
    a.add_option("--fit-along", f.options.shadingFitOptions.alongWeight,
                 "shading fit: weight of the height's change along the photo's lines (0 = off; keeps a fitted furrow a "
                 "line instead of blobs)")
        ->capture_default_str();
    a.add_flag("!--no-height-from-shading", f.options.heightFromShading,
               "keep the exemplars' depth: do not scale each region's height to the photo's shading contrast");
    a.add_flag("!--no-shading-fit", f.options.shadingFit,
               "after the scale, do not refit each region's coarse height (above 1.5 mm) to the photo's Lambertian "
               "shading; keep the synthesized height's shape");
    a.add_flag("!--keep-highlights", f.options.removeSpecular,
               "do not take the photo's specular highlights out (dichromatic model over the face) before the light, "
               "the synthesis and the depth scale");
    a.add_option("--skin-colour-px", f.options.specular.localSkinPx,
                 "highlight removal for the light estimate and the synthesis: the skin colour is local, a Gaussian of "
                 "this sigma (px) of the first pass's diffuse colour (0 = one skin colour for the face)")
        ->capture_default_str();
    a.add_option("--depth-skin-colour-px", f.options.depthSkinColourPx,
                 "highlight removal for the depth scale and the shading fit: the same, their own sigma (px; 0 = one "
                 "skin colour for the face)")
        ->capture_default_str();
    a.add_option("--min-coherence", f.options.minLineCoherence,
                 "detection: drop weak round lines whose mean orientation coherence is below this (beard stubble, "
                 "pores chained into a clump; 0 = off)")
        ->capture_default_str();
    a.add_option("--detect-along", f.options.detectAlongMm,
                 "detection: the photo smoothed along its local line direction first, sigma in mm of skin (0 = off): "
                 "furrows broken into short pieces by pores or noise are traced as one line")
        ->capture_default_str();
    a.add_option("--max-shading-share", f.options.detect.maxShadingShare,
                 "detection: drop lines whose trough the face mesh's own shading under the photo's light explains by "
                 "more than this share (the side of the nose, the alar groove; 0 = off)")
        ->capture_default_str();
    a.add_option("--fit-highlight", f.options.shadingFitOptions.highlightSoftness,
                 "shading fit: weigh each pixel's shading by 1 / (1 + (s / S)^2), s the highlight share taken out there "
                 "(0 = off)")
        ->capture_default_str();
    a.add_option("--max-depth", f.options.shadingScale.maxDepthMm,
                 "bound the height-from-shading scale so that a region's deepest point is at most this deep, mm "
                 "(0 = off; a scale at a bound is reported as not a measurement)")
        ->capture_default_str();
    // displacement (paper 3.3, last paragraph)
    a.add_option("--neighbourhood", f.options.displace.neighbourhoodPx, "wrinkle neighbourhood radius (px)")
        ->capture_default_str();
    a.add_option("--target-edge", f.options.displace.targetEdgePx, "refine masked faces to this edge length (px)")
        ->capture_default_str();
    a.add_option("--max-refine", f.options.displace.maxRefineIterations, "at most this many refinement rounds")
        ->capture_default_str();
    a.add_flag("--no-refine", f.noRefine, "do not refine the mesh");
    a.add_option("--smooth-iterations", f.options.displace.smoothing.iterations, "Laplacian smoothing iterations (0 = off)")
        ->capture_default_str();
    a.add_option("--smooth-step", f.options.displace.smoothing.step, "Laplacian step in (0, 1]")->capture_default_str();
    a.add_option("--smooth-weights", f.weights, "uniform | cotangent")->capture_default_str();
    a.add_option("--smooth-target", f.smoothTarget, "displacement | positions")->capture_default_str();
    a.add_option("--feather-rings", f.options.displace.featherRings, "smoothing feather outside the displaced area (rings)")
        ->capture_default_str();
    a.add_option("--occlusion-tolerance", f.options.displace.occlusionToleranceMm, "visibility depth tolerance (mm)")
        ->capture_default_str();
}

class ExemplarCache {
public:
    const ExemplarSet& get(const std::string& folder) {
        auto it = sets_.find(folder);
        if (it == sets_.end()) it = sets_.emplace(folder, ExemplarSet::load(folder)).first;
        return it->second;
    }

private:
    std::map<std::string, ExemplarSet> sets_;
};

/// Runs one job; throws on failure (nothing written then).
void runOne(const RunFlags& f, ExemplarCache& cache) {
    if (f.image.empty() || f.out.empty()) throw InvalidInputError("run: --image and --out are required");
    const bool fitMesh = f.mesh == "fit";
    std::string cameraSpec = f.camera;
    if (f.mesh == "builtin" && cameraSpec.empty() && !f.uv) cameraSpec = "fit";
    if (fitMesh) {
        if (f.uv || !f.camera.empty())
            throw InvalidInputError("run: --mesh fit brings its own camera; --camera and --uv need a mesh (--mesh FILE)");
    } else if (f.uv == !cameraSpec.empty()) {
        throw InvalidInputError("run: give exactly one of --camera JSON and --uv");
    }
    if (f.face < 0) throw InvalidInputError("run: --face must be >= 0");
    if (!(f.options.shadingScale.maxDepthMm >= 0)) throw InvalidInputError("run: --max-depth must be >= 0 (mm; 0 = off)");
    if (!(f.options.photoAlongMm >= 0)) throw InvalidInputError("run: --photo-along must be >= 0 (mm; 0 = off)");
    if (!(f.options.shadingFitOptions.alongWeight >= 0)) throw InvalidInputError("run: --fit-along must be >= 0 (0 = off)");
    if (!(f.options.specular.localSkinPx >= 0)) throw InvalidInputError("run: --skin-colour-px must be >= 0 (px; 0 = off)");
    if (!(f.options.depthSkinColourPx >= 0 && f.options.depthSkinColourPx <= 500))
        throw InvalidInputError("run: --depth-skin-colour-px must be in [0, 500] (px; 0 = off)");
    if (!(f.options.detectAlongMm >= 0 && f.options.detectAlongMm <= 20)) throw InvalidInputError("run: --detect-along must be in [0, 20] (mm; 0 = off)");
    if (!(f.options.minLineCoherence >= 0)) throw InvalidInputError("run: --min-coherence must be >= 0 (0 = off)");
    if (!(f.options.detect.maxShadingShare >= 0)) throw InvalidInputError("run: --max-shading-share must be >= 0 (0 = off)");
    if (!(f.options.shadingFitOptions.highlightSoftness >= 0))
        throw InvalidInputError("run: --fit-highlight must be >= 0 (0 = off)");
    WrinkleSynthOptions o = f.options;
    if (f.noRefine) o.displace.refine = false;
    o.light = parseLightMode(f.light);
    if (!f.lightDirection.empty()) {
        const Eigen::Vector3d d(f.lightDirection[0], f.lightDirection[1], f.lightDirection[2]);
        if (!(d.norm() > 0) || !d.allFinite()) throw InvalidInputError("--light-direction must be a non-zero X,Y,Z");
        if (!(o.cameraLight.ambient >= 0 && o.cameraLight.ambient < 1))
            throw InvalidInputError("--light-ambient must be in [0, 1)");
        o.knownLight = true;
        o.cameraLight.direction = d.normalized();
    }
    if (f.engine == "patchmatch") o.synth.engine = NnEngine::PatchMatch;
    else if (f.engine == "exact") o.synth.engine = NnEngine::Exact;
    else throw InvalidInputError("--engine must be patchmatch or exact");
    if (f.weights == "uniform") o.displace.smoothing.weights = LaplacianWeights::Uniform;
    else if (f.weights == "cotangent") o.displace.smoothing.weights = LaplacianWeights::Cotangent;
    else throw InvalidInputError("--smooth-weights must be uniform or cotangent");
    if (f.smoothTarget == "displacement") o.displace.smoothTarget = SmoothTarget::Displacement;
    else if (f.smoothTarget == "positions") o.displace.smoothTarget = SmoothTarget::Positions;
    else throw InvalidInputError("--smooth-target must be displacement or positions");
    if (!f.regions.empty())
        for (const auto& b : readUserBoxes(f.regions)) o.detect.userBoxes.push_back(b);
    WrinkleSynthOutputOptions oo;
    oo.meshFormat = f.meshFormat;
    oo.preview = f.preview;
    if (oo.meshFormat != "obj" && oo.meshFormat != "ply") throw InvalidInputError("--mesh-format must be obj or ply");

    checkWritableFolder(f.out);  // fail before minutes of work, not after

    WrinkleSynthInput in;
    in.name = f.image;
    in.image = readColorImage(f.image);
    DlibLandmarkOptions landmarkOptions;
    if (!o.landmarkModel.empty()) landmarkOptions.modelPath = o.landmarkModel;
    landmarkOptions.faceIndex = f.face;
    landmarkOptions.mirrorAverage = f.landmarksMirror;
    if (f.landmarksBoxJitter < 0) throw InvalidInputError("--landmarks-box-jitter must be >= 0");
    landmarkOptions.boxJitter = f.landmarksBoxJitter;
    std::vector<int> builtinLandmarks;
    FaceModel model;
    if (fitMesh || f.mesh == "builtin") {
        const std::string spec = f.model.empty() ? findDefaultData(kDefaultFaceModelFile) : f.model;
        model = std::filesystem::is_directory(spec) ? loadIctFaceModel(spec) : readFaceModel(spec);
    }
    if (!f.landmarks.empty()) in.landmarks = landmarksFromJson(readJson(f.landmarks), f.landmarks);
    if (fitMesh) {
        FaceFitOptions fitOptions = f.fit;
        fitOptions.mirrorSpreadWeighting = f.fitMirrorSpread == "landmark" ? MirrorSpreadWeighting::PerLandmark
                                           : f.fitMirrorSpread == "image"  ? MirrorSpreadWeighting::PerImage
                                           : f.fitMirrorSpread == "image-all" ? MirrorSpreadWeighting::PerImageAllTerms
                                                                              : MirrorSpreadWeighting::Off;
        fitFaceToPhoto(in, model, fitOptions, landmarkOptions);
        std::cout << in.faceFit->report() << "\n";
    } else if (f.mesh == "builtin") {
        in.mesh = model.rig.neutral;
        builtinLandmarks = model.rig.landmarkVertices;
    } else if (f.mesh == "procedural") {
        const Rig rig = builtinNeutralFace();
        in.mesh = rig.neutral;
        builtinLandmarks = rig.landmarkVertices;
    } else {
        in.mesh = cli::readMeshNoted("wrinkle-synth", f.mesh, f.units);
    }
    if (fitMesh) {
        // mesh, camera, landmarks and landmark vertices come from the fit
    } else if (!f.landmarkVertices.empty()) {
        in.landmarkVertices = landmarkVerticesFromJson(readJson(f.landmarkVertices), f.landmarkVertices, in.mesh.numVertices());
    } else {
        in.landmarkVertices = builtinLandmarks;
    }
    if (fitMesh) {
        // camera from the fit
    } else if (f.uv) {
        if (!in.mesh.hasUvs()) throw InvalidInputError(fileMessage(f.mesh, "mesh has no UVs, which --uv needs"));
        in.mapping = ImageMapping::throughUv();
    } else if (cameraSpec == "fit") {
        if (in.landmarkVertices.size() != 68)
            throw InvalidInputError("run: --camera fit needs the mesh's 68 landmark vertices (--landmark-vertices FILE, "
                                    "or --mesh builtin)");
        if (!in.landmarks.found()) {  // the photo's landmarks, found once and passed on to detection
            DlibLandmarkDetector det(landmarkOptions);
            in.landmarks = det.detect(in.image);
            if (!in.landmarks.found())
                throw InvalidInputError(fileMessage(f.image, "--camera fit: no face landmarks (" + in.landmarks.reason + ")"));
        }
        const double mmPerUnit = o.displace.mmPerUnit > 0 ? o.displace.mmPerUnit : millimetresPerUnit(in.mesh.units);
        double rms = 0;
        const Camera cam = fitCameraToLandmarks(in.mesh, in.landmarkVertices, in.landmarks, in.image.size(),
                                                mmPerUnit / 1000.0, f.focalPx, &rms);
        std::cout << "camera fit: 68 landmarks, reprojection RMS " << rms << " px, focal " << cam.intrinsics.fx
                  << " px, distance " << cam.worldToCamera.translation().norm() << " m (camera in report.json)\n";
        in.mapping = ImageMapping::throughCamera(cam);
    } else {
        const Camera cam = cameraFromJson(readJson(cameraSpec), cameraSpec);
        if (cam.intrinsics.width != in.image.cols || cam.intrinsics.height != in.image.rows)
            throw InvalidInputError(fileMessage(f.image, "image is " + std::to_string(in.image.cols) + "x" +
                                                             std::to_string(in.image.rows) + " but camera " + f.camera +
                                                             " is " + std::to_string(cam.intrinsics.width) + "x" +
                                                             std::to_string(cam.intrinsics.height)));
        in.mapping = ImageMapping::throughCamera(cam);
    }
    const std::string exemplars = f.exemplars.empty() ? findDefaultData(kDefaultExemplarsDir) : f.exemplars;
    if (!std::filesystem::is_directory(exemplars)) throw IoError(fileMessage(exemplars, "exemplar folder not found"));
    in.exemplars = cache.get(exemplars);

    // Ctrl-C / SIGTERM stop the job within one synthesis step, before anything is written.
    const WrinkleSynthResult r = runWrinkleSynth(in, o, interruptibleProgress(terminalProgress()));
    throwIfInterrupted();
    const auto names = saveWrinkleSynthOutputs(r, in, f.out, oo);
    std::cout << r.report() << "\nwrote " << f.out << "/{";
    for (size_t i = 0; i < names.size(); ++i) std::cout << (i ? ", " : "") << names[i];
    std::cout << "}\n";
}

int runBatch(const RunFlags& base) {
    std::ifstream file;
    std::istream* is = &std::cin;
    if (base.jobs != "-") {
        file.open(base.jobs);
        if (!file) throw IoError(fileMessage(base.jobs, "cannot open the job list"));
        is = &file;
    }
    installInterruptHandler();
    ExemplarCache cache;
    int total = 0, failed = 0, skipped = 0;
    bool stopped = false;
    std::vector<std::string> failures;
    std::string line;
    int lineNo = 0;
    while (std::getline(*is, line)) {
        ++lineNo;
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        if (interrupted()) {
            stopped = true;
            break;
        }
        ++total;
        RunFlags f = base;
        f.jobs.clear();
        const std::string tag = "job " + std::to_string(total) + " (line " + std::to_string(lineNo) + ")";
        bool skip = false;
        const int rc = runTool("wrinkle-synth run: " + tag, [&] {
            CLI::App jobApp{"job"};
            addRunOptions(jobApp, f);
            jobApp.parse(line, false);
            if (!f.noResume && !f.out.empty() && wrinkleSynthOutputsComplete(f.out, f.image)) {
                std::cout << "== " << tag << ": " << f.image << ": skipped, " << f.out << " is complete\n";
                skip = true;
                return int(kExitOk);
            }
            std::cout << "== " << tag << ": " << f.image << std::endl;
            runOne(f, cache);
            return int(kExitOk);
        });
        std::cout.flush();
        if (rc == kExitInterrupted) {  // the job stopped part way and wrote nothing
            stopped = true;
            --total;
            break;
        }
        if (skip) ++skipped;
        if (rc != kExitOk) {
            ++failed;
            failures.push_back(tag + " exit " + std::to_string(rc));
        }
    }
    if (interrupted()) stopped = true;
    std::cout << "batch: " << total << " job(s), " << (total - failed - skipped) << " succeeded, " << skipped
              << " skipped (already complete), " << failed << " failed";
    if (stopped) std::cout << " (interrupted: rerun the same job list to resume)";
    std::cout << "\n";
    for (const auto& s : failures) std::cout << "  failed: " << s << "\n";
    if (stopped) return kExitInterrupted;
    return failed ? kExitFailure : kExitOk;
}

}  // namespace

void addRunCommand(CLI::App& app, int& exitCode) {
    auto f = std::make_shared<RunFlags>();
    CLI::App* sub = app.add_subcommand(
        "run", "Whole offline stage for a photo: detect -> synthesize -> displace (paper section 3); writes wrinkled mesh, "
               "height.exr, wrinkle_map.exr + wrinkle_map_normal.png (UV space), regions.json, overlay.png, report.json, preview.png");
    addRunOptions(*sub, *f);
    sub->add_option("--jobs", f->jobs,
                    "batch: one job per line (run flags; flags given here are defaults), '-' = stdin; keeps going past "
                    "failed jobs, prints a summary, exits 1 when any failed. Ctrl-C / SIGTERM stops the running job "
                    "(its output is not written; a second signal kills at once), keeps finished jobs and exits 130; "
                    "rerunning the same list resumes: jobs whose --out already holds a complete result (report.json "
                    "naming the same --image) are skipped");
    sub->add_flag("--no-resume", f->noResume, "batch: redo jobs whose output folder is already complete");
    sub->callback([f, &exitCode] {
        if (!f->jobs.empty()) {
            exitCode = runBatch(*f);
            return;
        }
        installInterruptHandler();
        ExemplarCache cache;
        runOne(*f, cache);
        exitCode = kExitOk;
    });
}

}  // namespace wrinkle::cli
