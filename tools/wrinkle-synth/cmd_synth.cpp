// wrinkle-synth synth: height image from a gradient image or photo (paper 3.3, Eq. 1).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/synthesize.hpp"

namespace wrinkle::cli {

namespace {

struct SynthFlags {
    std::string input, mask, exemplars, out, preview, report, engine = "patchmatch", gradients = "auto", light, inputKind,
        lightElevations;
    SynthOptions options;
    bool noNormalize = false, noRestoreSpread = false, noFitOperator = false, noOperatorRelight = false;
    // options whose default is per input (recommendedSynthOptions): used only when given
    CLI::Option *levels = nullptr, *emIterations = nullptr, *knn = nullptr, *pmFirst = nullptr, *fitOperator = nullptr,
                *noFit = nullptr, *operatorPrior = nullptr, *lightCrop = nullptr, *lightStep = nullptr,
                *operatorCg = nullptr, *mmPerPixel = nullptr;
};

// The input's gradient and its kind: a PNG/JPG is a photo; a gradient EXR declares its
// kind (attribute wrinkleGradientKind) or --input-kind does; neither is an error (issue 18:
// an undeclared height gradient went down the photo route and scored below a flat zero).
cv::Mat readInputGradient(const std::string& path, const std::string& flagKind, GradientKind& kind, double& declaredMm) {
    declaredMm = 0;
    if (!std::filesystem::is_regular_file(path)) throw IoError(fileMessage(path, "input not found"));
    std::string ext = std::filesystem::path(path).extension().string();
    for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    const GradientKind given = flagKind.empty() ? GradientKind::Unknown : parseGradientKind(flagKind, "--input-kind");
    if (ext == ".exr") {
        const ExrImage img = readExr(path, {"gx", "gy"});
        GradientKind declared = GradientKind::Unknown;
        const auto a = img.attributes.find(kGradientKindAttribute);
        if (a != img.attributes.end()) {
            try {
                declared = parseGradientKind(a->second, std::string("attribute ") + kGradientKindAttribute);
            } catch (const InvalidInputError& e) {
                throw InvalidInputError(fileMessage(path, e.what()));
            }
        }
        const auto pitch = img.attributes.find(kMmPerPixelAttribute);
        if (pitch != img.attributes.end()) {
            char* end = nullptr;
            declaredMm = std::strtod(pitch->second.c_str(), &end);
            if (end == pitch->second.c_str() || *end != 0 || !(declaredMm > 0) || !std::isfinite(declaredMm))
                throw InvalidInputError(fileMessage(path, std::string("attribute ") + kMmPerPixelAttribute + " '" +
                                                              pitch->second + "' is not a positive number"));
        }
        if (declared != GradientKind::Unknown && given != GradientKind::Unknown && declared != given)
            throw InvalidInputError(fileMessage(path, std::string("the EXR declares '") + toString(declared) +
                                                          "' gradients but --input-kind says '" + toString(given) + "'"));
        kind = declared != GradientKind::Unknown ? declared : given;
        if (kind == GradientKind::Unknown)
            throw InvalidInputError(fileMessage(path, std::string("the gradient EXR does not say what it is (no '") +
                                                          kGradientKindAttribute +
                                                          "' attribute): pass --input-kind photo (a luminance gradient), "
                                                          "height-sobel or height-central (mm per pixel) or "
                                                          "slope-central (mm per mm)"));
        cv::Mat g;
        cv::merge(std::vector<cv::Mat>{img.channel("gx"), img.channel("gy")}, g);
        if (!cv::checkRange(g)) throw InvalidInputError(fileMessage(path, "gradient has NaN or infinite values"));
        return g;
    }
    if (isHeightKind(given))
        throw InvalidInputError(fileMessage(path, std::string("--input-kind ") + toString(given) +
                                                      " needs a gradient EXR; a PNG/JPG input is a photo"));
    kind = GradientKind::Luminance;
    return gradientFromImage(readColorImage(path));
}

int runSynth(SynthFlags f) {
    GradientKind kind = GradientKind::Unknown;
    double declaredMm = 0;
    const cv::Mat g = readInputGradient(f.input, f.inputKind, kind, declaredMm);
    const ExemplarSet set = ExemplarSet::load(f.exemplars);
    // the per-input defaults (issue 18, measured in synth_indep_bench), then every flag given
    const ExemplarGradients requested = f.gradients == "texture" ? ExemplarGradients::Texture
                                        : f.gradients == "relit" ? ExemplarGradients::Relit
                                                                 : ExemplarGradients::Auto;
    SynthOptions preset = recommendedSynthOptions(kind, set, !f.light.empty(), requested);
    if (f.noOperatorRelight && requested == ExemplarGradients::Auto && kind != GradientKind::Unknown && !isHeightKind(kind))
        preset = recommendedSynthOptions(kind, set, !f.light.empty(),
                                         autoExemplarGradients(set, !f.light.empty(), false));
    SynthOptions o = f.options;
    o.inputKind = kind;
    o.operatorRelight = preset.operatorRelight && !f.noOperatorRelight;
    if (!f.mmPerPixel->count() && declaredMm > 0) o.inputMmPerPixel = declaredMm;  // the EXR's wrinkleMmPerPixel
    if (!f.levels->count()) o.pyramidLevels = preset.pyramidLevels;
    if (!f.emIterations->count()) o.emIterations = preset.emIterations;
    if (!f.knn->count()) o.enrichmentK = preset.enrichmentK;
    if (!f.pmFirst->count()) o.pmIterationsFirst = preset.pmIterationsFirst;
    if (!f.operatorPrior->count()) o.operatorFit.priorWeight = preset.operatorFit.priorWeight;
    if (!f.operatorCg->count()) o.operatorFit.cgIterations = preset.operatorFit.cgIterations;
    if (!f.lightCrop->count()) o.lightSearch.maxSide = preset.lightSearch.maxSide;
    if (!f.lightStep->count()) o.lightSearch.azimuthStepDeg = preset.lightSearch.azimuthStepDeg;
    if (!f.lightElevations.empty()) o.lightSearch.elevationsDeg = parseNumberList(f.lightElevations, "--light-elevations");
    else o.lightSearch.elevationsDeg = preset.lightSearch.elevationsDeg;
    o.fitOperator = f.fitOperator->count() ? true : f.noFit->count() ? false : preset.fitOperator;
    o.normalizeContrast = !f.noNormalize;
    o.restoreSpread = !f.noRestoreSpread;
    if (f.engine == "exact") o.engine = NnEngine::Exact;
    else if (f.engine == "patchmatch") o.engine = NnEngine::PatchMatch;
    else throw InvalidInputError("--engine must be 'exact' or 'patchmatch'");
    if (f.gradients == "texture") o.exemplarGradients = ExemplarGradients::Texture;
    else if (f.gradients == "relit") o.exemplarGradients = ExemplarGradients::Relit;
    else if (f.gradients == "auto") o.exemplarGradients = ExemplarGradients::Auto;
    else throw InvalidInputError("--gradients must be 'auto', 'texture' or 'relit'");
    if (!f.light.empty()) {
        const std::vector<double> v = parseNumberList(f.light, "--light");
        if (v.size() < 2 || v.size() > 3) throw InvalidInputError("--light takes AZIMUTH,ELEVATION[,AMBIENT] in degrees");
        o.hasLight = true;
        o.light = lightFromAngles(v[0], v[1], v.size() > 2 ? v[2] : 0.35);
    }
    cv::Mat mask;
    if (!f.mask.empty()) {
        mask = readGrayImage(f.mask);
        if (mask.size() != g.size()) throw InvalidInputError(fileMessage(f.mask, "mask size differs from the input's"));
    }
    const SynthResult r = synthesize(g, mask, set, o, terminalProgress());
    ExrImage out;
    out.add("h", r.height);
    writeExr(f.out, out);
    std::cout << r.report() << "\nwrote " << f.out;
    if (!f.preview.empty()) {
        writeImage(f.preview, heightPreview(r.height, set.exemplars.front().mmPerPixel));
        std::cout << ", " << f.preview;
    }
    if (!f.report.empty()) {
        nlohmann::json j = {{"provenance", provenance("wrinkle-synth synth")},
                            {"input", f.input}, {"mask", f.mask}, {"exemplars", f.exemplars},
                            {"engine", r.engine}, {"windows", r.windows}, {"energy", r.energy},
                            {"energyLevel", r.energyLevel}, {"contrastScale", r.contrastScale},
                            {"spreadScale", r.spreadScale}, {"relit", r.relit}, {"operatorRelight", r.operatorRelit},
                            {"route", r.route}, {"inputKind", toString(o.inputKind)},
                            {"seconds", {{"total", r.timeTotal}, {"prepare", r.timePrepare}, {"search", r.timeSearch},
                                         {"vote", r.timeVote}, {"knn", r.timeKnn}, {"light", r.timeLight}}}};
        if (r.relit) {
            const auto& d = r.light.light.direction;
            j["light"] = {{"method", r.light.method}, {"direction", {d.x(), d.y(), d.z()}}, {"ambient", r.light.light.ambient}};
        }
        writeJson(f.report, j);
        std::cout << ", " << f.report;
    }
    std::cout << "\n";
    return kExitOk;
}

}  // namespace

void addSynthCommand(CLI::App& app, int& exitCode) {
    auto f = std::make_shared<SynthFlags>();
    CLI::App* sub = app.add_subcommand("synth", "Synthesize a wrinkle height image from a gradient image or photo (paper 3.3, Eq. 1)");
    sub->add_option("--input,input", f->input, "gradient EXR (channels gx, gy) or an RGB photo (PNG/JPG: Sobel of its luminance)")->required();
    sub->add_option("--exemplars,-e", f->exemplars, "exemplar set folder (manifest.json + EXRs, from wrinkle-extract)")->required();
    sub->add_option("--out,-o", f->out, "output height EXR (channel h, millimetres; 0 outside the mask)")->required();
    sub->add_option("--mask,-m", f->mask, "PNG, nonzero = synthesize (default: the whole image)");
    sub->add_option("--preview", f->preview, "preview PNG: height colour map beside its shaded relief");
    sub->add_option("--report", f->report, "JSON with energies, timings and the light used");
    sub->add_option("--patch-size", f->options.patchSize, "window side w in pixels (odd)")->capture_default_str();
    sub->add_option("--lambda", f->options.lambda, "weight of the height term of Eq. 1 (heights in mm)")->capture_default_str();
    f->emIterations = sub->add_option("--em-iterations", f->options.emIterations,
                                      "EM iterations per pyramid level (default per input, see README)");
    f->levels = sub->add_option("--levels", f->options.pyramidLevels, "pyramid levels (1 = single scale; default per input)");
    sub->add_option("--engine", f->engine, "nearest-neighbour engine: patchmatch or exact (slow oracle)")->capture_default_str();
    sub->add_option("--threads,-j", f->options.threads, "worker threads (results do not depend on it)")->capture_default_str();
    sub->add_option("--seed", f->options.seed, "PatchMatch seed")->capture_default_str();
    f->mmPerPixel = sub->add_option("--mm-per-pixel", f->options.inputMmPerPixel,
                                    "input pitch in mm/px; 0 = the EXR's wrinkleMmPerPixel attribute, else the exemplars'")
                        ->capture_default_str();
    sub->add_option("--input-kind", f->inputKind,
                    "what a gradient EXR input is, when it does not say (attribute wrinkleGradientKind): photo (luminance "
                    "gradient), height-sobel or height-central (mm per pixel), slope-central (mm per mm, e.g. "
                    "facelab patch's gradient.exr); PNG/JPG inputs are photos");
    sub->add_option("--gradients", f->gradients,
                    "exemplar gradients for a photo: auto (relit under --light, else the set's texture gradients, a set of "
                    "rotated copies re-formed through its unrotated exemplar's operator; relit under an estimated light for a "
                    "height-only set), relit (shade exemplar heights under the photo's light) or "
                    "texture (the set's own, the paper); height-gradient inputs always use the exemplars' height gradients")
        ->capture_default_str();
    sub->add_option("--light", f->light, "photo light AZIMUTH,ELEVATION[,AMBIENT] (deg; azimuth -90 = from the top) "
                                         "for --gradients relit; default: estimated from the input");
    f->lightCrop = sub->add_option("--light-crop", f->options.lightSearch.maxSide,
                                   "relit route, light estimated: side of the input crop searched (px; default per input)");
    f->lightStep = sub->add_option("--light-step", f->options.lightSearch.azimuthStepDeg,
                                   "relit route, light estimated: coarse azimuth step (deg; default per input)");
    sub->add_option("--light-elevations", f->lightElevations,
                    "relit route, light estimated: elevations tried, comma-separated degrees (default per input)");
    sub->add_flag("--no-operator-relight", f->noOperatorRelight,
                  "a set of rotated copies: do not re-form the copies' gradients through a linear operator fitted to "
                  "the unrotated exemplar (the default, then the texture route); --gradients auto then relights them "
                  "under an estimated light");
    sub->add_flag("--no-normalize", f->noNormalize, "do not match the input's gradient contrast to the exemplars'");
    sub->add_flag("--no-restore-spread", f->noRestoreSpread, "keep the averaged (flatter) heights of the E-step");
    f->fitOperator = sub->add_flag("--fit-operator", "texture route: refine the height through a linear operator fitted to it "
                                                    "and the input, K * H ~ G_f (default for photos on the texture route)");
    f->noFit = sub->add_flag("--no-fit-operator", "do not run the operator fit")->excludes(f->fitOperator);
    f->operatorPrior = sub->add_option("--operator-prior", f->options.operatorFit.priorWeight,
                                       "operator fit: weight of the EM height (default per input)");
    sub->add_option("--operator-kernel", f->options.operatorFit.kernelSize, "operator fit: kernel side (odd)")
        ->capture_default_str();
    sub->add_option("--operator-rounds", f->options.operatorFit.rounds, "operator fit: fit / solve rounds")
        ->capture_default_str();
    f->operatorCg = sub->add_option("--operator-cg", f->options.operatorFit.cgIterations,
                                    "operator fit: CG iterations per solve (default per input)");
    sub->add_option("--pm-em", f->options.pmIterationsEm, "PatchMatch sweeps per later M-step")->capture_default_str();
    sub->add_option("--pm-level", f->options.pmIterationsLevel, "PatchMatch sweeps of a finer level's first M-step")
        ->capture_default_str();
    f->knn = sub->add_option("--knn", f->options.enrichmentK,
                             "k-NN enrichment: nearest exemplar windows per window (0 = off; default per input)");
    f->pmFirst = sub->add_option("--pm-first", f->options.pmIterationsFirst,
                                 "PatchMatch sweeps of the first pass (default per input)");
    sub->add_flag("--robust-voting", f->options.robustVoting, "E-step weights |d|^-0.6 (Kwatra r = 0.8)");
    sub->callback([f, &exitCode] { exitCode = runSynth(*f); });
}

}  // namespace wrinkle::cli
