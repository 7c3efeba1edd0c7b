/// \file synth/synthesize.hpp
/// Gradient-domain texture optimization (paper 3.3, Eq. 1): synthesize a height
/// image H_s (mm) for an input gradient image G_f from an exemplar set, so that
/// local gradient windows match G_f and local height windows match the exemplars:
///   E = sum_p |g_p - g'_p|^2 + lambda |h_p - h_q|^2   over w x w windows.
/// EM as in Kwatra et al. 2005 with the paper's changes: the gradient channels are
/// fixed to G_f in every M-step; the first pass matches gradients only (the
/// initialisation from G_f); the E-step averages the overlapping matched height
/// windows. Coarse-to-fine pyramid with warm starts; only pixels inside the mask
/// (plus the window support) are synthesized, the rest is 0 and costs nothing.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/progress.hpp"
#include "wrinkle/synth/exemplar_set.hpp"
#include "wrinkle/synth/gradient_fit.hpp"
#include "wrinkle/synth/gradient_kind.hpp"
#include "wrinkle/synth/light.hpp"
#include "wrinkle/synth/operator_fit.hpp"

namespace wrinkle {

/// Nearest-neighbour engine of the M-step.
enum class NnEngine {
    Exact,      ///< brute force over every exemplar window (the test oracle; slow)
    PatchMatch  ///< propagation + random search + k-NN enrichment (default)
};

/// Which gradients the exemplar windows are matched with. A height-gradient input
/// (SynthOptions::inputKind HeightSobel / HeightCentral) is always matched with the
/// exemplars' own height gradients, whatever this says (the route follows the kind).
enum class ExemplarGradients {
    Texture,  ///< the set's own gx, gy (Sobel of the scan's texture; the paper)
    Relit,    ///< gx, gy of the exemplar heights shaded under the photo's light (relightExemplar)
    Auto      ///< autoExemplarGradients(set, hasLight, operatorRelight)
};

/// The route ExemplarGradients::Auto takes for a photo against `set` (issue 18, measured in
/// tests/bench/synth_indep_bench on the independent set and the face lab's): Relit when a
/// light is given or the set has height gradients only; Texture when the set's own gradients
/// share one light (ExemplarSet::texturesShareOneLight: the operator fit learns the photo's
/// response; relit under an estimated light scored -0.02 on the independent photos, whose
/// shading is not the relit model's); for the paper's rotated copies, whose textures carry
/// the crop's light rotated with them, Texture with `operatorRelight` (the copies re-formed
/// under the crop's light, SynthOptions::operatorRelight), else Relit under an estimated light
/// (texture gradients as they are scored 0.695 / 0.619 on the face lab's photos).
ExemplarGradients autoExemplarGradients(const ExemplarSet& set, bool lightGiven, bool operatorRelight = false);
/// Options of synthesize() (paper 3.3, Eq. 1); sizes in px of the input gradient.
struct SynthOptions {
    int patchSize = 5;            ///< w, window side in pixels (odd, >= 3)
    double lambda = 10.0;         ///< weight of the height term (heights in mm), paper value
    int emIterations = 1;         ///< EM iterations per level (after the gradient-only pass at the coarsest)
    int pyramidLevels = 2;        ///< 1 = single scale; each level halves the size
    NnEngine engine = NnEngine::PatchMatch;
    int threads = 2;              ///< worker threads (results do not depend on it)
    unsigned seed = 1;            ///< seed of the PatchMatch generators
    bool normalizeContrast = true;///< scale G_f so its 1.4826*MAD spread equals the exemplars' (FINDINGS: exposure);
                                  ///< not applied with height-gradient sets (their inputs are in mm per pixel)
    bool robustVoting = false;    ///< E-step weights |d|^-0.6 (Kwatra r = 0.8) instead of a plain average
    bool restoreSpread = true;    ///< rescale H_s by the least-squares gain making its relit / height gradient match
                                  ///< the normalized input (undoes EM flattening); only for height-gradient sets
                                  ///< and a given light (Texture gradients or an estimated light: no change)
    bool fitGradients = true;     ///< beyond the paper: after EM, Gauss-Newton fit of H_s to the input gradients
                                  ///< through the exemplars' known gradient model (relit or height-gradient sets;
                                  ///< synth/gradient_fit.hpp); no effect for Texture sets
    GradientFitOptions gradientFit;
    bool fitOperator = false;     ///< beyond the paper (issue 18): on the texture route, after EM, fit a linear operator
                                  ///< K (G_f ~ K * H) to H_s and the input and refine H_s through it (synth/operator_fit.hpp)
    OperatorFitOptions operatorFit;
    bool operatorRelight = false; ///< texture route on a set whose textures do not share one light (rotated copies):
                                  ///< re-form the rotated copies' gradients as K * h with K fitted to the unrotated
                                  ///< exemplars' height and texture (synth/operator_fit.hpp), all under the crop's light
    double inputMmPerPixel = 0.0; ///< pitch of the input, mm/px; 0 = same as the exemplars (no resampling)
    double stopTolerance = 1e-3;  ///< stop a level's EM when the relative energy change is below this
    // PatchMatch engine
    int pmIterationsFirst = 4;    ///< PatchMatch sweeps of the gradient-only pass at the coarsest level
    int pmIterationsLevel = 1;    ///< sweeps of the first M-step at a finer level (warm start)
    int pmIterationsEm = 4;       ///< sweeps per later M-step (warm start from the previous one; 4: final energy
                                  ///< within 5 % of the exact engine, synth_bench --compare-only)
    int enrichmentK = 8;          ///< k nearest exemplar windows per exemplar window (0 = off)
    int randomCandidates = 0;     ///< uniformly random candidates over all exemplars per pixel per sweep (0: measured
                                  ///< no worse in synth_bench and ~25 % faster search: each is a cache miss; the
                                  ///< random initialisation and the k-NN enrichment already jump between exemplars)
    int searchSteps = 8;          ///< random-search radii per sweep (geometric, from half the exemplar side to 1 px)
    bool cacheKnn = true;         ///< keep the k-NN tables in the set's folder (cache_knn_*.bin)
    // Light (beyond the paper). Relit is the default because it measured better than Texture
    // in tests/bench/synth_bench (same light and 60 deg apart; see the synth notes in the commit log)
    ExemplarGradients exemplarGradients = ExemplarGradients::Relit;
    /// What the input gradient is (synth/gradient_kind.hpp). Height kinds take the height route
    /// (exemplar gradients = Sobel of their heights, no contrast normalization, central differences
    /// converted to Sobel's values); Luminance and Unknown take exemplarGradients' route.
    GradientKind inputKind = GradientKind::Unknown;
    bool hasLight = false;        ///< Relit: use `light`; false = estimateLightFromGradients on each input
    Light light;                  ///< the photo's light when hasLight (e.g. estimateLightFromNormals)
    LightSearchOptions lightSearch;  ///< used when the light is estimated from the input

    /// Throws InvalidInputError naming the bad field.
    void validate() const;
};

/// Options measured best for one input of `inputKind` against `set` as a whole process
/// (tests/bench/synth_indep_bench, issue 18), the defaults of `wrinkle-synth synth`:
///  - photo (Luminance or Unknown) on the texture route (autoExemplarGradients, or `requested`
///    Texture): one pyramid level, the gradient-only pass (emIterations 0, 3 sweeps), no k-NN
///    tables, and the operator fit (priorWeight 0.01, 15 CG iterations);
///    with operatorRelight on when `requested` is Auto (a set of rotated copies takes the texture
///    route through it);
///  - photo on the relit route (a light given, a height-only set, or `requested` Relit): one
///    level, the gradient-only pass (3 sweeps), no k-NN tables, then the gradient fit;
///  - height gradient: the height route with emIterations 0 and no k-NN tables.
/// The k-NN tables are off because a cold table costs more than it saves for one input against a
/// small set; with many inputs against one set they are cached (SynthOptions::cacheKnn).
/// exemplarGradients is `requested` (Auto: the route follows the kinds and the light).
SynthOptions recommendedSynthOptions(GradientKind inputKind, const ExemplarSet& set, bool lightGiven,
                                     ExemplarGradients requested = ExemplarGradients::Auto);

/// Per-pixel match: exemplar id (-1 = not synthesized) and window centre in it.
struct SynthResult {
    cv::Mat height;               ///< CV_32F, input size, mm; 0 outside the mask
    cv::Mat matchExemplar;        ///< CV_32S exemplar index of each pixel's window, -1 outside
    cv::Mat matchPosition;        ///< CV_32SC2 (x, y) window centre in that exemplar (finest level)
    std::vector<double> energy;   ///< Eq. 1 energy after every M-step (all levels, coarse first), per window
    std::vector<int> energyLevel; ///< pyramid level of each energy entry (0 = finest)
    double contrastScale = 1.0;   ///< factor applied to G_f by contrast normalization (finest level)
    double spreadScale = 1.0;     ///< gain applied by restoreSpread
    long long windows = 0;        ///< synthesized windows at the finest level
    double meanPatchDistance = 0; ///< mean final window distance (Eq. 1 terms) at the finest level
    double timePrepare = 0, timeKnn = 0, timeSearch = 0, timeVote = 0, timeTotal = 0;  ///< seconds
    std::string engine;           ///< "exact" or "patchmatch"
    std::string route;            ///< "texture", "relit" or "height-gradient": what the exemplars were matched with
    bool relit = false;           ///< exemplar gradients were relit under `light`
    bool operatorRelit = false;   ///< texture route with the rotated copies re-formed (SynthOptions::operatorRelight)
    LightEstimate light;          ///< the light used (method "given" or "gradients") when relit
    double timeLight = 0;         ///< seconds spent estimating the light and relighting
    bool fitted = false;          ///< the gradient fit ran (fitGradients and a known gradient model)
    double fitResidualBefore = 0, fitResidualAfter = 0;  ///< mean squared gradient residual over the mask
    double timeFit = 0;           ///< seconds in the gradient fit (or the operator fit)
    bool operatorFitted = false;  ///< the operator fit ran (fitOperator on the texture route)
    double explainedBefore = 0, explainedAfter = 0;  ///< share of the input's gradient energy the fitted operator explains

    std::string report() const;
};

/// Synthesizes H_s for `gradientXY` (CV_32FC2 gx, gy, e.g. gradientFromImage) where
/// `mask` (CV_8U, nonzero = synthesize; empty = everywhere) is set.
/// Throws InvalidInputError on an empty/invalid set, wrong types, size mismatch or NaN.
SynthResult synthesize(const cv::Mat& gradientXY, const cv::Mat& mask, const ExemplarSet& exemplars,
                       const SynthOptions& options = {}, const ProgressCallback& progress = {});

/// 8-bit BGR preview of a height image (mm): a colour map (turbo; 0 mm = mid, range
/// +-max|h|) beside the height shaded from the top-left, side by side (2W x H).
cv::Mat heightPreview(const cv::Mat& heightMm, double mmPerPixel = 0.25);

/// Reusable synthesizer: prepares the exemplar pyramid and k-NN tables once and
/// runs many inputs (e.g. one photo per expression) against them.
class Synthesizer {
public:
    Synthesizer(const ExemplarSet& exemplars, const SynthOptions& options = {});
    ~Synthesizer();
    Synthesizer(const Synthesizer&) = delete;
    Synthesizer& operator=(const Synthesizer&) = delete;

    SynthResult run(const cv::Mat& gradientXY, const cv::Mat& mask, const ProgressCallback& progress = {});
    /// Relit sets: run under `light` (as hasLight with this light), e.g. one region's local
    /// light after another's. The light-independent pyramid is kept; a new light only
    /// re-forms the relit gradients, a pass over the texels (n . l > 0 everywhere: shading is
    /// linear in the light; an exemplar with attached shadow is relit directly), plus the
    /// k-NN tables when enrichmentK > 0. Throws InvalidInputError for a Texture synthesizer
    /// or a bad light.
    SynthResult run(const cv::Mat& gradientXY, const cv::Mat& mask, const Light& light,
                    const ProgressCallback& progress = {});
    const SynthOptions& options() const;
    /// Pyramid + k-NN tables (or cache load) of the last preparation; with
    /// Relit and no given light, preparation is redone when the estimated light changes.
    double preparationSeconds() const;

    struct Impl;
private:
    Impl* impl_;
};

}  // namespace wrinkle
