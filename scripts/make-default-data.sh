#!/usr/bin/env bash
# Makes the repository's realistic defaults under data/ from ../shared/data (run it
# again after changing the packer or the extraction; never edit the outputs by hand):
#   data/ict_face.wfm          the ICT-FaceKit face area as one checked binary (wrinkle-model
#                              pack: neutral, 55 expression deltas (all but PupilDilate_L/R,
#                              which move nothing in the face area), 10 identity modes,
#                              UVs, triangles, 68 landmark and the rigid vertices; 16-bit deltas;
#                              then the 68 vertices where dlib puts its landmarks, calibrated on
#                              face-lab renders: wrinkle-model calibrate-landmarks)
#   data/ICT-FaceKit-LICENSE.txt   its MIT licence
#   data/exemplars_lps/        the Lee Perry-Smith forehead exemplar set (wrinkle-extract, the
#                              README's command: 2048^2 bake, forehead crop, 6 rotations),
#                              with its CC BY 3.0 attribution (ATTRIBUTION.txt, LICENSE.txt)
# Usage: scripts/make-default-data.sh [BUILD_DIR] [SHARED_DATA_DIR]
#   BUILD_DIR defaults to build-release (the tools wrinkle-model and wrinkle-extract are
#   built there when missing); SHARED_DATA_DIR to $WRINKLE_DATA_DIR, else ../shared/data.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build-release}
shared=${2:-${WRINKLE_DATA_DIR:-$root/../shared/data}}
ict="$shared/ict-facekit"
lps="$shared/leeperrysmith"
for f in "$ict/generic_neutral_mesh.obj" "$ict/LICENSE" "$lps/LeePerrySmith.obj" "$lps/LeePerrySmith_License.txt"; do
  [ -f "$f" ] || { echo "make-default-data: $f not found (give SHARED_DATA_DIR)" >&2; exit 2; }
done
if [ ! -x "$build/tools/wrinkle-model" ] || [ ! -x "$build/tools/wrinkle-extract" ]; then
  [ -f "$build/build.ninja" ] || cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
  ninja -C "$build" wrinkle-model wrinkle-extract
fi
data="$root/data"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$build/tools/wrinkle-model" pack --ict "$ict" --out "$data/ict_face.wfm"
# where dlib puts the 68 landmarks on this model (20 face-lab renders of random identities)
"$build/tools/wrinkle-model" calibrate-landmarks "$data/ict_face.wfm" --renders 20
cp "$ict/LICENSE" "$data/ICT-FaceKit-LICENSE.txt"

"$build/tools/wrinkle-extract" --mesh "$lps/LeePerrySmith.obj" --texture "$lps/Map-COL.jpg" \
  --displacement "$lps/Infinite-Level_02_Disp_NoSmoothUV-4096.jpg" --mm-per-unit 900 --disp-scale 4 \
  --resolution 2048 --crop-uv forehead=0.40,0.77,0.60,0.88 --out "$tmp/exemplars_lps"
rm -f "$tmp/exemplars_lps/uv_height.exr"   # the whole-face bake (15 MB) is not part of the set
cp "$lps/LeePerrySmith_License.txt" "$tmp/exemplars_lps/LICENSE.txt"
cat >"$tmp/exemplars_lps/ATTRIBUTION.txt" <<'TXT'
These exemplars (height and gradient images of forehead skin) are derived from
"Infinite, 3D Head Scan" by Lee Perry-Smith, based on a work at www.triplegangers.com,
licensed under Creative Commons Attribution 3.0 Unported (LICENSE.txt beside this file).
Made by libwrinkle's scripts/make-default-data.sh with wrinkle-extract (level-2 base mesh,
4096^2 displacement map, 2048^2 bake, forehead crop, six rotations).
TXT
rm -rf "$data/exemplars_lps"
mv "$tmp/exemplars_lps" "$data/exemplars_lps"
du -sh "$data/ict_face.wfm" "$data/exemplars_lps"
