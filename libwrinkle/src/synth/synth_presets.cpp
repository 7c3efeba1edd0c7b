// The measured per-input defaults of synthesis (synthesize.hpp, recommendedSynthOptions).
#include "wrinkle/synth/synthesize.hpp"

namespace wrinkle {

ExemplarGradients autoExemplarGradients(const ExemplarSet& set, bool lightGiven, bool operatorRelight) {
    if (lightGiven || isHeightKind(set.gradientKind)) return ExemplarGradients::Relit;
    if (set.texturesShareOneLight() || operatorRelight) return ExemplarGradients::Texture;
    return ExemplarGradients::Relit;
}

SynthOptions recommendedSynthOptions(GradientKind inputKind, const ExemplarSet& set, bool lightGiven,
                                     ExemplarGradients requested) {
    SynthOptions o;
    o.inputKind = inputKind;
    o.exemplarGradients = requested;
    if (isHeightKind(inputKind)) {
        // synth_indep_bench, 4 height cases: 0.993 at 1.21 s CPU (defaults) -> 0.995 at 0.57 s
        o.emIterations = 0;
        o.enrichmentK = 0;
        return o;
    }
    // synth_indep_bench, the face lab's 4 + 4 photos (same light / 60 deg) against its 6 rotated
    // copies: texture + operator fit 0.695 / 0.619; relit under an estimated light 0.842 / 0.832
    // (library defaults, 5.6 s CPU with cold k-NN tables; 1 level, gradient-only pass, no k-NN
    // 0.835 / 0.842 at 2.5 s, most of it the light search); the copies re-formed through the
    // crop's operator (operatorRelight) + texture route + operator fit 0.834 / 0.856 at 0.82 s
    o.operatorRelight = requested == ExemplarGradients::Auto;  // Texture asked for: the set's own, the paper's
    const ExemplarGradients route =
        requested == ExemplarGradients::Auto ? autoExemplarGradients(set, lightGiven, o.operatorRelight) : requested;
    if (route == ExemplarGradients::Relit) {
        o.pyramidLevels = 1;
        o.emIterations = 0;
        o.pmIterationsFirst = 3;
        o.enrichmentK = 0;
        return o;
    }
    // synth_indep_bench, 4 photo cases: texture route 0.622; + operator fit 0.785; 1 level,
    // gradient-only pass, no k-NN tables + operator fit 0.855 (prior 0.01: 0.861)
    o.pyramidLevels = 1;
    o.emIterations = 0;
    o.pmIterationsFirst = 3;
    o.enrichmentK = 0;
    o.fitOperator = true;
    o.operatorFit.priorWeight = 0.01;
    o.operatorFit.cgIterations = 15;  // 8 photo cases: 30 -> 15 iterations 0.839 -> 0.839, -0.03 s CPU
    return o;
}

}  // namespace wrinkle
