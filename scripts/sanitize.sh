#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (build-asan/). Exits non-zero on any failure or sanitizer report.
# Usage: scripts/sanitize.sh [ctest args, e.g. -R Tracker]
#   WRINKLE_JOBS=N       build parallelism (default: all cores)
#   WRINKLE_TEST_JOBS=N  ctest parallelism (default: WRINKLE_JOBS)
# RelWithDebInfo at -O1 with asserts on: about 3x faster than a Debug build under
# the sanitizers, with the same reports (line numbers from -g, frame pointers kept).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
bash scripts/setup-deps.sh
jobs=${WRINKLE_JOBS:-$(nproc)}
mkdir -p build-asan
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" -DWRINKLE_SANITIZE=ON -DWRINKLE_BUILD_BENCHMARKS=OFF >build-asan.configure.log
# -k 0: build every target that can be built; a test whose executable failed to
# build shows up as "Not Run" (a failure) in the ctest summary instead of hiding the rest.
build_ok=0
cmake --build build-asan -j "$jobs" -- -k 0 || build_ok=$?
cd build-asan
# The consumer test builds a separate project without sanitizers: skip it here.
# halt_on_error: any report fails the test that produced it (children included).
# The OpenNI2 tests (suites OpenNI2, OpenNI2Dummy, OpenNI2Cli: the Dummy device,
# recording, playback, face-track on them) run apart, one at a time, with what
# OpenNI2 and its drivers still hold at exit suppressed (libwrinkle never shuts
# OpenNI2 down, see libwrinkle/src/capture/detail_openni2.hpp); leaks of
# libwrinkle's own allocations in them are still reported.
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
rc=0
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:halt_on_error=1 \
  ctest --output-on-failure -j "${WRINKLE_TEST_JOBS:-$jobs}" --timeout 1800 -E 'example.consumer|OpenNI2' "$@" 2>&1 |
  tee ctest-asan.log || rc=1
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:halt_on_error=1 LSAN_OPTIONS=suppressions=$root/scripts/lsan-openni2.supp \
  ctest --output-on-failure --timeout 600 -R 'OpenNI2' "$@" 2>&1 | tee -a ctest-asan.log || rc=1
[ "$build_ok" -eq 0 ] || { echo "sanitize: some targets failed to build (see above)"; rc=1; }
exit "$rc"
