#!/usr/bin/env bash
# The headline figures of a benchmark run as one table: reads OUT/<bench>.txt (the
# logs scripts/bench.sh keeps) and writes OUT/summary.md (markdown table) and
# OUT/summary.json (one object per row). A headline is a line that states a
# target, a speed, an accuracy or a quality figure; the benchmarks print them in
# these shapes, so the table follows whatever they measured, nothing is typed in.
# Usage: scripts/bench_summary.sh OUT_DIR
set -euo pipefail
out=${1:?output folder}
pattern='target|median|^speed |^accuracy |^defaults |^paper rule|time per capture|shapes meet|^exact vs patchmatch|^  (same light|60 deg|height-gradient)|^  *[0-9]+x[0-9]+ +landmarks|^default |^extraction |^peak memory|^independent '
md="$out/summary.md.tmp"
json="$out/summary.json.tmp"
{
  echo "| benchmark | figure |"
  echo "|---|---|"
} >"$md"
echo "[" >"$json"
first=1
for log in "$out"/*_bench.txt; do
  [ -f "$log" ] || continue
  name=$(basename "$log" .txt)
  while IFS= read -r line; do
    text=$(printf '%s' "$line" | sed -E 's/^ +//; s/ +/ /g')
    printf '| %s | %s |\n' "$name" "$(printf '%s' "$text" | sed 's/|/\\|/g')" >>"$md"
    esc=$(printf '%s' "$text" | sed 's/\\/\\\\/g; s/"/\\"/g')
    [ $first -eq 1 ] || echo "," >>"$json"
    first=0
    printf '  {"bench": "%s", "figure": "%s"}' "$name" "$esc" >>"$json"
  done < <(grep -E "$pattern" "$log" | grep -v '^{"bench":' || true)
done
printf '\n]\n' >>"$json"
mv "$md" "$out/summary.md"
mv "$json" "$out/summary.json"
