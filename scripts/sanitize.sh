#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (build-asan/). Exits non-zero on any failure or sanitizer report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-deps.sh
mkdir -p build-asan
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DWRINKLE_SANITIZE=ON \
  -DWRINKLE_BUILD_BENCHMARKS=OFF >build-asan.configure.log
cmake --build build-asan -j "${WRINKLE_JOBS:-$(nproc)}"
cd build-asan
# The consumer test builds a separate project without sanitizers: skip it here.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j "${WRINKLE_JOBS:-$(nproc)}" -E 'example.consumer' "$@"
