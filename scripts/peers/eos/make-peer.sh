#!/usr/bin/env bash
# Builds the eos peer driver (eos_driver.cpp) OUTSIDE the repository, in ${EOS_BUILD:-/tmp/eos}.
# Needs: a checkout of https://github.com/patrikhuber/eos (its include/; the submodules are not
# needed) in $EOS_SRC; Eigen 3 (libeigen3-dev); cereal, toml11 and rapidjson headers (Debian
# libcereal-dev, libtoml11-dev, rapidjson-dev: installed, or unpacked with `apt-get download` +
# `dpkg -x` under $EOS_DEPS/usr/include); nnls.h from https://github.com/hmatuschek/eigen3-nnls
# (src/nnls.h) in $EOS_DEPS/usr/include. Nothing of eos is copied into this repository.
# Usage: EOS_SRC=/path/to/eos [EOS_DEPS=/tmp/eosdeps/root] scripts/peers/eos/make-peer.sh
set -euo pipefail
: "${EOS_SRC:?set EOS_SRC to a checkout of patrikhuber/eos}"
out=${EOS_BUILD:-/tmp/eos}
deps=${EOS_DEPS:-/tmp/eosdeps/root}
mkdir -p "$out"
g++ -std=c++17 -O2 -DNDEBUG -I "$EOS_SRC/include" -I "$deps/usr/include" -I /usr/include/eigen3 \
    "$(dirname "$0")/eos_driver.cpp" -o "$out/eos_driver"
echo "$out/eos_driver"
