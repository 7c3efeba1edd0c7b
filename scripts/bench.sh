#!/usr/bin/env bash
# Runs every benchmark (tests/bench/*_bench.cpp, built in Release) and writes
# OUT/report.md (a summary table of the headline figures, then every log),
# OUT/summary.json (those rows) and OUT/report.json. Each benchmark prints its own figures and
# ratios against baselines measured in the same run; lines it prints that start
# with '{"bench":' are collected into report.json as they are.
# Usage: scripts/bench.sh BUILD_DIR OUT_DIR [bench-name ...]
set -euo pipefail
build=${1:?build folder}
out=${2:?output folder}
shift 2
mkdir -p "$out"
benches=("$@")
if [ ${#benches[@]} -eq 0 ]; then
  for b in "$build"/tests/bench/*_bench; do [ -x "$b" ] && benches+=("$(basename "$b")"); done
fi
md="$out/report.md.tmp"
{
  echo "# libwrinkle benchmark report"
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- machine: $(nproc) cores, $(awk '/MemTotal/{printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
  echo "- build: $(grep -m1 CMAKE_BUILD_TYPE "$build/CMakeCache.txt" | cut -d= -f2)"
  echo "- paper's figures for comparison: about 10 s per expression for wrinkle synthesis, about 20 ms per frame for tracking (2014 quad-core + GTX 580)"
  echo
} >"$md"
echo "[" >"$out/report.json.tmp"
first=1
for b in "${benches[@]}"; do
  echo "== $b"
  log="$out/$b.txt"
  set +e
  "$build/tests/bench/$b" >"$log" 2>&1
  status=$?
  set -e
  cat "$log"
  { echo "## $b"; echo; [ $status -ne 0 ] && echo "**exit status $status**" && echo; echo '```'; grep -v '^{"bench":' "$log"; echo '```'; echo; } >>"$md"
  while IFS= read -r line; do
    [ $first -eq 1 ] || echo "," >>"$out/report.json.tmp"
    first=0
    echo "  $line" >>"$out/report.json.tmp"
  done < <(grep '^{"bench":' "$log" || true)
done
echo "]" >>"$out/report.json.tmp"
# Headline table first (scripts/bench_summary.sh: summary.md + summary.json), then each log.
bash "$(dirname "$0")/bench_summary.sh" "$out"
{
  sed -n '1,/^- paper/p' "$md"
  echo
  echo "## Summary"
  echo
  cat "$out/summary.md"
  echo
  sed -n '/^## /,$p' "$md"
} >"$md.final"
rm "$md"
mv "$md.final" "$out/report.md"
mv "$out/report.json.tmp" "$out/report.json"
echo "bench: report in $out/report.md, $out/summary.json and $out/report.json"
