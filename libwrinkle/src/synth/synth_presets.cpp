// The measured per-input defaults of synthesis (synthesize.hpp, recommendedSynthOptions).
#include "wrinkle/synth/synthesize.hpp"

namespace wrinkle {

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
    if (requested == ExemplarGradients::Relit) return o;
    if (requested == ExemplarGradients::Auto && (lightGiven || isHeightKind(set.gradientKind))) return o;  // relit
    // synth_indep_bench, 4 photo cases: texture route 0.622; + operator fit 0.785; 1 level,
    // gradient-only pass, no k-NN tables + operator fit 0.855 (prior 0.01: 0.861)
    o.pyramidLevels = 1;
    o.emIterations = 0;
    o.pmIterationsFirst = 3;
    o.enrichmentK = 0;
    o.fitOperator = true;
    o.operatorFit.priorWeight = 0.01;
    return o;
}

}  // namespace wrinkle
