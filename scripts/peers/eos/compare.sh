#!/usr/bin/env bash
# eos vs libwrinkle vs the generic neutral on the same landmarks (README, "Face fit on data the
# project did not make"). Usage, from the repository root after a Release build and make-peer.sh:
#   build-release/tests/bench/face_fit_scan_bench --ict 12 --seed 21 --seed 77 --dump /tmp/fitcmp
#   DUMP=/tmp/fitcmp scripts/peers/eos/compare.sh
# Prints one score line per case and variant: libwrinkle (written by the bench), eos with the
# prior our fit uses (lambda = (landmarkSigma x box width)^2 / 3) and all blendshapes, the same
# without blendshapes (eos_noexpr), eos's example lambda 30 with and without blendshapes.
set -euo pipefail
D=${DUMP:?set DUMP to face_fit_scan_bench --dump DIR}
B=${BENCH:-build-release/tests/bench/face_fit_scan_bench}
E=${EOS_DRIVER:-/tmp/eos/eos_driver}
names=$(cd "$D" && ls ./*.lm | sed 's|^\./||; s/\.lm$//')
"$E" "$D" $names >"$D/eos_prior.log"
"$E" "$D" --no-expr $names >"$D/eos_noexpr.log"
"$E" "$D" --lambda 30 --tag _l30 $names >"$D/eos_l30.log"
"$E" "$D" --no-expr --lambda 30 --tag _l30 $names >"$D/eos_noexpr_l30.log"
for n in $names; do
  for k in libwrinkle eos eos_noexpr eos_l30 eos_noexpr_l30; do
    if [[ $n == lps_* ]]; then "$B" --score-lps "$D/$n.$k.obj" | tail -1
    else "$B" --score-ict "$D/$n.truth.obj" "$D/$n.$k.obj"; fi
  done
done
