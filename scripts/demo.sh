#!/usr/bin/env bash
# The demo (README command 1): runs the pipeline on the ICT-FaceKit face (the
# repository's data/ict_face.wfm) with the CLIs, writes results and previews to OUT,
# and a static OUT/index.html with the pictures and the figures measured in this run.
# Usage: scripts/demo.sh BUILD_DIR OUT_DIR   (WRINKLE_DATA_DIR=... adds real-data stages)
set -euo pipefail
build=${1:?build folder}
out=${2:?output folder}
tools="$build/tools"
mkdir -p "$out"
rm -f "$out/stages.tsv"
data=${WRINKLE_DATA_DIR:-}
if [ -z "$data" ] && [ -d "$(dirname "$0")/../../shared/data" ]; then
  data=$(cd "$(dirname "$0")/../../shared/data" && pwd)
fi

# stage NAME DESCRIPTION COMMAND...: runs, times, logs; a failed stage is reported, not fatal.
failed=0
stage() {
  local name=$1 desc=$2; shift 2
  local log="$out/$name.log" t0 t1 status
  printf '%-22s %s ... ' "$name" "$desc"
  t0=$(date +%s.%N)
  set +e
  "$@" >"$log" 2>&1
  status=$?
  set -e
  t1=$(date +%s.%N)
  local secs
  secs=$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.2f", b-a}')
  if [ $status -eq 0 ]; then echo "ok (${secs} s)"; else echo "FAILED (exit $status, see $log)"; failed=1; fi
  printf '%s\t%s\t%s\t%s\n' "$name" "$desc" "$secs" "$status" >>"$out/stages.tsv"
}

# The face every stage below uses: the ICT-FaceKit face model (the repository's
# data/ict_face.wfm; with ../shared its ict-facekit folder), a real scanned face.
stage face "ICT-FaceKit face rig + preview" "$tools/facelab" face --rig ict --expression mouthSmile_L --out "$out/face"

# Exemplars (paper 3.1): from a built-in wrinkled scan, six rotations; with real data
# also from the Lee Perry-Smith scan (base mesh + displacement map route).
# The built-in scan is the skin patch of the built-in exemplar set written as a wrinkled
# mesh (M_e) with its photo as the texture (T_e) and the unwrinkled sheet as the smooth
# face; wrinkle-extract measures, bakes, crops and rotates it like a real scan.
stage scan "built-in wrinkled skin scan (mesh + texture)" "$tools/facelab" patch --size 256 --wrinkles 7 \
  --seed 20140816 --scan --out "$out/scan"
stage exemplars "exemplar set from the scan (6 rotations)" "$tools/wrinkle-extract" --mesh "$out/scan/scan.obj" \
  --texture "$out/scan/photo.png" --smooth "$out/scan/smooth.obj" --units mm --resolution 256 \
  --crop forehead=0,0,256,256 --out "$out/exemplars" --preview
exemplars="$out/exemplars"
if [ -n "$data" ] && [ -d "$data/leeperrysmith" ]; then
  lps="$data/leeperrysmith"
  stage exemplars_lps "Lee Perry-Smith exemplar set" "$tools/wrinkle-extract" --mesh "$lps/LeePerrySmith.obj" \
    --texture "$lps/Map-COL.jpg" --displacement "$lps/Infinite-Level_02_Disp_NoSmoothUV-4096.jpg" \
    --mm-per-unit 900 --disp-scale 4 --resolution 2048 --crop-uv forehead=0.40,0.77,0.60,0.88 \
    --out "$out/exemplars_lps" --preview
fi

# Synthesis (paper 3.3, Eq. 1) on a rendered skin photo whose true height is known.
stage patch "rendered skin photo with known wrinkles" "$tools/facelab" patch --out "$out/patch" --seed 7
stage synth "height from the photo (PatchMatch EM)" "$tools/wrinkle-synth" synth "$out/patch/photo.png" \
  --exemplars "$exemplars" -o "$out/synth_height.exr" --preview "$out/synth_preview.png" --report "$out/synth_report.json"

# The whole offline stage (paper 3, Fig. 2) on a rendered photo of the ICT-FaceKit face
# (the repository's data/ict_face.wfm when ../shared is absent) with ground-truth
# wrinkles (raised brows deepen the forehead lines): facelab writes the photo, the camera
# (camera.json), the wrinkle-free mesh it was rendered from (mesh.obj), its landmark
# vertices and the true height at every pixel (true_height.exr); wrinkle-synth run
# detects, synthesizes and displaces; facelab compare scores it.
# 780x1140 at focal 1725 px: 0.32 mm of skin per pixel on the forehead (at 520x760, 0.48 mm
# per pixel, the synthesized forehead lines came out as broken, noisy bands: correlation with
# the truth 0.29 with the Lee Perry-Smith exemplars, 0.50 here with --photo-smooth 0.5).
stage capture_photo "rendered wrinkled ICT face photo (780x1140)" "$tools/facelab" capture --rig ict --mode frame \
  --wrinkles --weights browInnerUp_L=0.8,browInnerUp_R=0.8,browOuterUp_L=0.6,browOuterUp_R=0.6 \
  --width 780 --height 1140 --focal 1725 --distance 0.55 --out "$out/photo"
stage detect "salient wrinkle regions (dlib landmarks)" "$tools/wrinkle-synth" detect --image "$out/photo/rgb.png" \
  --out "$out/detect"
# --photo-smooth 0.5: the photo band-limited (sigma 0.5 mm of skin) before matching, which
# raised the correlation with the truth on this photo (0.47 -> 0.50 with the Lee Perry-Smith
# exemplars, 0.51 -> 0.56 with the built-in scan's).
run_synth() {  # $1 = stage suffix, $2 = exemplar folder, $3 = description
  stage "run$1" "photo -> detect -> synthesize -> displace ($3)" "$tools/wrinkle-synth" run --image "$out/photo/rgb.png" \
    --mesh "$out/photo/mesh.obj" --units cm --camera "$out/photo/camera.json" \
    --landmark-vertices "$out/photo/landmark_vertices.json" --exemplars "$2" --photo-smooth 0.5 --out "$out/run$1" --preview
  stage "score_run$1" "synthesized vs true height ($3)" "$tools/facelab" compare --height "$out/run$1/height.exr" \
    --true-height "$out/photo/true_height.exr" --report "$out/run$1/score.json" --picture "$out/run$1/comparison.png" \
    --picture-height 480 --photo "$out/photo/rgb.png" --mesh "$out/run$1/wrinkled.obj" --mesh-units cm \
    --camera "$out/photo/camera.json"
}
run_synth "" "$exemplars" "exemplars of the built-in scan"
# the repository's Lee Perry-Smith set (data/exemplars_lps, made by scripts/make-default-data.sh;
# with ../shared also the one extracted above)
root=$(cd "$(dirname "$0")/.." && pwd)
run_synth _lps "$root/data/exemplars_lps" "Lee Perry-Smith exemplars"
if [ -d "$out/exemplars_lps" ]; then run_synth _lps_extracted "$out/exemplars_lps" "Lee Perry-Smith exemplars (extracted here)"; fi
# The same photo as a person would give it: no mesh, no camera, no exemplars; the face
# model is fitted to dlib's landmarks and the repository's defaults do the rest.
stage run_plain "plain photo -> fitted face -> wrinkled mesh (all defaults)" "$tools/wrinkle-synth" run \
  --image "$out/photo/rgb.png" --out "$out/run_plain" --preview
stage score_run_plain "synthesized vs true height (all defaults)" "$tools/facelab" compare \
  --height "$out/run_plain/height.exr" --true-height "$out/photo/true_height.exr" --report "$out/run_plain/score.json"
if [ -n "$data" ] && [ -f "$data/photos/biden.jpg" ]; then
  stage detect_biden "salient wrinkle regions on the Biden portrait" "$tools/wrinkle-synth" detect \
    --image "$data/photos/biden.jpg" --out "$out/detect_biden"
  # The whole stage on the portrait with no flag but the photo: the ICT face model fitted
  # to dlib's landmarks, the repository's Lee Perry-Smith exemplars, the height scaled to
  # the photo's shading. preview.png shows the whole face and a close-up under a raking light.
  stage run_biden "Biden portrait -> fitted face -> wrinkled mesh (all defaults)" \
    "$tools/wrinkle-synth" run --image "$data/photos/biden.jpg" --out "$out/run_biden" --preview
fi

# Personalized rig (paper 4) from rendered RGB-D scan sets of the ICT-FaceKit face (cm,
# ARKit-named shapes; the template is the ICT model with its identity modes), then
# tracking (4.1).
stage scans "rendered RGB-D scan sets (5 views each)" "$tools/facelab" capture --rig ict --mode scans \
  --expressions neutral,jawOpen,mouthSmile_L,browInnerUp_L --out "$out/scans"
stage rig "personalized rig on the ICT template (OBJ + glTF)" "$tools/face-track" build-rig --captures "$out/scans" \
  --template ict --out "$out/rig"
# Wrinkled blendshapes (paper 4): scan sets with the face lab's true wrinkles, seen by a
# closer, sharper camera than a Kinect (0.48 mm per pixel); the rig
# keeps each expression smooth and wrinkled (wrinkled/<name>.obj, rig_wrinkled.gltf).
stage scans_wrinkled "rendered RGB-D scan sets with true wrinkles (720x900)" "$tools/facelab" capture --rig ict \
  --mode scans --wrinkles --width 720 --height 900 --focal 1150 --distance 0.55 \
  --expressions neutral,jawOpen,mouthSmile_L,browInnerUp_L --out "$out/scans_wrinkled"
stage rig_wrinkled "personalized rig with wrinkled expressions" "$tools/face-track" build-rig \
  --captures "$out/scans_wrinkled" --template ict --exemplars "$exemplars" --out "$out/rig_wrinkled"
# The performance moves the shapes both personalized rigs have; it is tracked with them
# (paper 4.1) and, for comparison, with the true rig (all of the model's shapes).
stage sequence "rendered RGB-D performance (90 frames, 3 shapes)" "$tools/facelab" capture --rig ict \
  --mode sequence --frames 90 --shapes jawOpen,mouthSmile_L,browInnerUp_L --out "$out/sequence"
stage score_rig "built rig vs the true face" "$tools/facelab" compare --rig "$out/rig" --true-rig ict \
  --report "$out/rig/score.json"
stage track "tracked with the personalized rig (CSV + glTF)" "$tools/face-track" run --rig "$out/rig" \
  --source "tum:$out/sequence" --out "$out/track" --preview --frames 90
stage score_track "tracked (personalized rig) vs true weights and head pose" "$tools/facelab" compare \
  --tracking "$out/track/tracking.csv" --true-sequence "$out/sequence" --report "$out/track/score.json"
# Wrinkled animation: the performance tracked with the wrinkled rig; its wrinkle maps are
# blended by the tracked weights in the previews and in viewer.html (linked below).
stage track_wrinkled "tracked with the wrinkled rig (viewer.html, wrinkled previews)" "$tools/face-track" run \
  --rig "$out/rig_wrinkled" --source "tum:$out/sequence" --out "$out/track_wrinkled" --preview --frames 90
stage track_true_rig "tracked with the true rig" "$tools/face-track" run --rig ict --source "tum:$out/sequence" \
  --out "$out/track_true_rig" --frames 90
stage score_track_true_rig "tracked (true rig) vs true weights and head pose" "$tools/facelab" compare \
  --tracking "$out/track_true_rig/tracking.csv" --true-sequence "$out/sequence" --report "$out/track_true_rig/score.json"

# ---- index.html --------------------------------------------------------------
{
  echo '<!doctype html><html><head><meta charset="utf-8"><title>libwrinkle demo</title>'
  echo '<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}img{max-width:100%;border:1px solid #ccc}td,th{padding:4px 10px;text-align:left}</style></head><body>'
  echo "<h1>libwrinkle demo</h1><p>Run on $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores.</p>"
  echo '<h2>Stages</h2><table><tr><th>stage</th><th>what</th><th>seconds</th><th>status</th></tr>'
  while IFS=$'\t' read -r n d s st; do
    [ "$st" = 0 ] && st=ok || st="failed ($st)"
    echo "<tr><td>$n</td><td>$d</td><td>$s</td><td>$st</td></tr>"
  done <"$out/stages.tsv"
  echo '</table>'
  echo '<h2>Against the ground truth</h2><p>The face lab knows what it rendered: the true wrinkle height at every photo'
  echo 'pixel, the true rig and the true weights and head pose of the performance. <code>facelab compare</code> scores'
  echo 'the outputs (JSON beside each: run*/score.json, rig/score.json, track/score.json).</p>'
  while IFS=$'\t' read -r n d s st; do
    case "$n" in score_*) echo "<h3>$d</h3><pre>$(sed 's/&/\&amp;/g; s/</\&lt;/g' "$out/$n.log")</pre>" ;; esac
  done <"$out/stages.tsv"
  echo '<h2>What each stage reported</h2>'
  while IFS=$'\t' read -r n d s st; do
    echo "<h3>$n</h3><pre>$(tail -n 15 "$out/$n.log" | sed 's/&/\&amp;/g; s/</\&lt;/g')</pre>"
  done <"$out/stages.tsv"
  echo '<h2>Pictures</h2>'
  find "$out" \( -name '*preview*.png' -o -name '*overlay*.png' -o -name 'comparison.png' \) -not -path '*/track/preview/*' -not -path '*/track_wrinkled/preview/*' \
    | sort | while read -r p; do
    rel=${p#"$out"/}
    echo "<h3>$rel</h3><img src=\"$rel\" alt=\"$rel\">"
  done
  [ -f "$out/track_wrinkled/viewer.html" ] && echo '<h2>Wrinkled animation</h2><p><a href="track_wrinkled/viewer.html">track_wrinkled/viewer.html</a>: the tracked performance with the wrinkle maps blended by the tracked weights (play/pause, frame slider, wrinkles on/off).</p>'
  first=$(find "$out/track/preview" -name '*.png' 2>/dev/null | sort | sed -n '45p')
  [ -n "$first" ] && echo "<h3>tracking: input beside the tracked rig (frame 45)</h3><img src=\"${first#"$out"/}\">"
  echo '<p>Credits: ICT Face Model (c) 2020 USC ICT, MIT; Lee Perry-Smith head scan, CC BY 3.0 (triplegangers.com).</p></body></html>'
} >"$out/index.html.tmp"
mv "$out/index.html.tmp" "$out/index.html"
# The README's picture (docs/demo.png) is this run's comparison picture with the
# repository's Lee Perry-Smith exemplars: photo | true height | synthesized height |
# wrinkled mesh in the photo's camera (facelab compare).
if [ -f "$out/run_lps/comparison.png" ]; then cp "$out/run_lps/comparison.png" "$out/demo.png"; fi
echo "demo: results in $out (open $out/index.html)"
exit $failed
