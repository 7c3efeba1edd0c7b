#!/usr/bin/env bash
# Installs the Debian 12 packages libwrinkle needs to build, test and run its demo.
# A no-op when everything is already present. Needs root (or sudo) only when
# something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev            # linear algebra everywhere
  libopencv-dev            # images, Sobel, resampling; other formats via the codec plugin
  libpng-dev libjpeg-dev   # PNG/JPEG read directly (start-up: imgcodecs loads ~140 libraries)
  libnanoflann-dev         # kd-trees for closest points
  libopenmesh-dev          # PLY/OFF I/O, subdivision
  libceres-dev             # cluster-rigid registration
  libopenexr-dev           # float images with named channels
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libdlib-dev libdlib-data # 68-point face landmarks + HOG face detector
  nlohmann-json3-dev       # JSON manifests
  libtinygltf-dev          # glTF 2.0 export
  libcli11-dev             # command-line parsing in tools/
  libopenni2-dev           # optional OpenNI2 capture backend
  libblas-dev liblapack-dev
  chromium                 # headless viewer tests (software WebGL)
)
# Needed as commands, from whatever package provides them: npm installs three.js
# (viewer.html) and gltf-validator into the build tree. A machine with NodeSource's
# nodejs (which bundles npm and conflicts with Debian's npm package) already has both,
# so Debian's nodejs + npm are installed only when the commands are missing.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  PACKAGES+=(nodejs npm)
fi

# Optional groups: --fuzz adds clang's libFuzzer runtime (scripts/fuzz.sh).
for arg in "$@"; do
  case "$arg" in
    --fuzz) PACKAGES+=(clang libclang-rt-14-dev) ;;
    *) echo "setup-deps: unknown option $arg" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup-deps: done"
