// Private state of the synthesizer (synthesize.hpp) shared by its files, one role each:
// synthesize.cpp (options, the coarse-to-fine EM loop), synth_pyramid.cpp (exemplar
// libraries per level, targets, k-NN tables), synth_relight.cpp (relit exemplar gradients),
// synth_vote.cpp (the E-step), synth_gain.cpp (spread restoration); the M-step's searches
// are in nn_search.cpp, the window data in detail_patches.hpp.
#pragma once

#include <array>
#include <chrono>
#include <numeric>
#include <opencv2/core.hpp>
#include <vector>

#include "synth/detail_patches.hpp"
#include "wrinkle/synth/synthesize.hpp"

namespace wrinkle {
namespace synth_detail {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// One pyramid level of the input: its target windows, matches and distances.
struct Level {
    TargetLevel t;
    std::vector<Match> nnf;
    std::vector<float> dist;
    cv::Mat mask;  // unpadded CV_8U
    double contrast = 1;
};

/// Resize a plane by 0.5^level with area averaging.
cv::Mat downsample(const cv::Mat& m, int level);
/// A plane of an exemplar resampled to a library level (factor f = 0.5^level * pitch);
/// derivative planes are divided by f (per larger pixel).
cv::Mat toLevel(const cv::Mat& plane, double f, bool derivative);
/// Appends gx, gy of about 4k valid texels of one exemplar level (contrast normalization).
void spreadSamples(const ExemplarLevel& L, std::vector<float>& samples);
/// Builds the target of one level (window centres near the mask, full windows only);
/// normalize: scale the input's gradients so that their spread equals the library's.
void buildTarget(Level& L, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask, const PatchLibrary& lib,
                 bool normalize);
/// E-step: each pixel's height = (weighted) average of the matched windows covering it;
/// also writes the target's height channel.
cv::Mat vote(const PatchLibrary& lib, Level& L, bool robust, int threads);
/// Writes H (CV_32F, the target's size) into the target's height channel.
void setHeight(const PatchLibrary& lib, TargetLevel& t, const cv::Mat& H);
inline double meanOf(const std::vector<float>& d) {
    return d.empty() ? 0.0 : std::accumulate(d.begin(), d.end(), 0.0) / double(d.size());
}

}  // namespace synth_detail

struct Synthesizer::Impl {
    SynthOptions opt;
    ExemplarSet set;                 // the caller's set (shallow copies of the planes)
    double exMm = 0.25;
    std::vector<synth_detail::PatchLibrary> libs;  // 0 = finest, for the prepared light
    bool prepared = false;
    Light preparedLight;
    enum GradModel { kTexture, kHeight, kRelit };
    ExemplarGradients mode = ExemplarGradients::Texture;  // the resolved route: Texture or Relit (never Auto)
    bool heightRoute = false;        // a height-gradient input: exemplar gradients = Sobel of their heights
    bool operatorRelit = false;      // rotated copies' gradients re-formed through the crop's operator
    GradModel gradModel = kTexture;  // how the prepared exemplar gradients relate to their heights
    double prepSeconds = 0;
    // Relit sets: per level and exemplar, the level's gradients of the unit normal's three
    // components, interleaved (dx nx, dy nx, dx ny, dy ny, dx nz, dy nz per texel). Without
    // attached shadows (n . l > 0 everywhere) shading is linear in the light, so the relit
    // gradients of any light are (1 - ambient) * sum_c l_c * grad(n_c): a new light costs a
    // pass over the texels instead of a new pyramid (the per-region lights of wrinkle-synth).
    std::vector<std::vector<cv::Mat>> normalGrad;              // [level][exemplar], CV_32FC(6)
    std::vector<std::array<cv::Mat, 3>> normals;               // full resolution, per exemplar (shadow test)
    std::vector<synth_detail::Level> levelBuffers;                           // run()'s per-level state, reused
    GradientFitWorkspace fitWorkspace;                         // ... and the fit's planes
    std::array<cv::Mat, 3> scratch;                            // ... and run()'s finest-level temporaries

    // gradientsFinal = false: the relit path, where relight() then writes and quantizes the
    // gradients and prepareFor() builds the k-NN tables (so neither is done twice)
    void prepare(const ExemplarSet& s, bool gradientsFinal = true);
    void prepareFor(const Light* light);
    void buildKnnTables();
    void buildNormalGradients();
    void relight(const Light& light);
    SynthResult run(const cv::Mat& gradientXY, const cv::Mat& mask, const Light* light, const ProgressCallback& progress);
    // the least-squares gain of the known gradient operator on H toward the finest level's
    // (contrast-normalized) input g, in [1, 1.5] (synth_gain.cpp)
    double spreadGain(const cv::Mat& H, const synth_detail::Level& finest, const std::vector<cv::Mat>& g);
};

}  // namespace wrinkle
