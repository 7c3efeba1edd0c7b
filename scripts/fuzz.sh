#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UBSan) and runs each
# for a bounded time. Usage: scripts/fuzz.sh [seconds-per-target, default 120] [target ...]
#   scripts/fuzz.sh --ledger   minutes and runs per target over every recorded run (out/fuzz/ledger.csv)
# Crashes land in out/fuzz/<target>/crash-*; turn each into a regression test
# (tests/reliability_test.cpp, ImageContainer.*) once fixed.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--ledger" ]; then  # totals per target over every recorded run
  awk -F, '{s[$2]+=$3; r[$2]+=$4; c[$2]+=$5} END {for (t in s) printf "%-16s %6.1f min %10d runs %d crash files\n", t, s[t]/60, r[t], c[t]}' out/fuzz/ledger.csv
  exit 0
fi
secs=${1:-120}
bash scripts/setup-deps.sh --fuzz
mkdir -p build-fuzz
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DWRINKLE_BUILD_FUZZERS=ON -DWRINKLE_SANITIZE=ON -DWRINKLE_BUILD_TESTS=OFF -DWRINKLE_BUILD_TOOLS=OFF \
  -DWRINKLE_BUILD_EXAMPLES=OFF >build-fuzz.configure.log
targets=(fuzz_mesh fuzz_exr fuzz_depth_png fuzz_json fuzz_tum fuzz_face_model fuzz_landmark_cache)
cmake --build build-fuzz --target "${targets[@]}"
shift || true
if [ $# -gt 0 ]; then targets=("$@"); fi
out=out/fuzz
mkdir -p "$out"
# Seed corpora made by the project itself.
seed() { mkdir -p "$out/$1/corpus"; }
seed fuzz_mesh; printf '\x00v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n' > "$out/fuzz_mesh/corpus/tri.obj"
printf '\x01ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' > "$out/fuzz_mesh/corpus/tri.ply"
printf '\x02OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' > "$out/fuzz_mesh/corpus/tri.off"
seed fuzz_json; printf '{"fx":525,"fy":525,"cx":319.5,"cy":239.5,"width":640,"height":480,"rotation":[1,0,0,0,1,0,0,0,1],"translation":[0,0,0]}' > "$out/fuzz_json/corpus/cam.json"
seed fuzz_tum; printf '# depth\n0.0 depth/0.png\n0.033 depth/1.png\n\xff# rgb\n0.001 rgb/0.png\n0.034 rgb/1.png\n' > "$out/fuzz_tum/corpus/pair.txt"
seed fuzz_exr; seed fuzz_depth_png
# the face model's header and the start of its payload (data/ict_face.wfm); the target seals
# the checksum of odd-ending inputs so that the structural checks get fuzzed
seed fuzz_face_model; head -c 400 data/ict_face.wfm > "$out/fuzz_face_model/corpus/head.wfm"
# a landmark model cache of 1 part, 1 cascade, 2 feature pixels, one depth-1 tree (the target seals it)
seed fuzz_landmark_cache
python3 - "$out/fuzz_landmark_cache/corpus/tiny.wlmc" <<'PY'
import struct, sys
payload = struct.pack("<I2f", 2, 0.5, 0.5) + struct.pack("<III", 1, 2, 1) + struct.pack("<2I", 0, 0) + \
    struct.pack("<4f", 0.1, 0.2, -0.1, 0.3) + struct.pack("<I2If", 1, 0, 1, 0.05) + struct.pack("<4f", 0.01, 0.02, 0.03, 1.0)
open(sys.argv[1], "wb").write(b"WRKLLMC\0" + struct.pack("<IIQqQQ", 1, 0, 0, 0, len(payload), 0) + payload)
PY
python3 - "$out" <<'PY' || true
import struct, sys, zlib
out = sys.argv[1]
def png(w, h, bitdepth, ctype, raw):
    def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bitdepth, ctype, 0, 0, 0)) + \
        chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
open(out + "/fuzz_depth_png/corpus/d16.png", "wb").write(png(2, 2, 16, 0, b"\x00\x10\x00\x20\x00" + b"\x00\x30\x00\x40"))
# A valid 3x2 uncompressed scanline EXR with float channels gx, gy, h: OpenEXR is not
# instrumented, so without a real file the fuzzer never gets past the magic number.
def attr(name, typ, data): return name + b"\0" + typ + b"\0" + struct.pack("<i", len(data)) + data
w, h, chans = 3, 2, [b"gx", b"gy", b"h"]
chlist = b"".join(c + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1) for c in chans) + b"\0"
box = struct.pack("<iiii", 0, 0, w - 1, h - 1)
hdr = b"\x76\x2f\x31\x01" + struct.pack("<i", 2) + attr(b"channels", b"chlist", chlist) + \
    attr(b"compression", b"compression", b"\0") + attr(b"dataWindow", b"box2i", box) + \
    attr(b"displayWindow", b"box2i", box) + attr(b"lineOrder", b"lineOrder", b"\0") + \
    attr(b"pixelAspectRatio", b"float", struct.pack("<f", 1)) + \
    attr(b"screenWindowCenter", b"v2f", struct.pack("<ff", 0, 0)) + attr(b"screenWindowWidth", b"float", struct.pack("<f", 1)) + b"\0"
lines = []
for y in range(h):
    data = b"".join(struct.pack("<" + "f" * w, *[0.1 * (x + y + i) for x in range(w)]) for i in range(len(chans)))
    lines.append(struct.pack("<ii", y, len(data)) + data)
offsets, pos = [], len(hdr) + 8 * h
for l in lines: offsets.append(pos); pos += len(l)
open(out + "/fuzz_exr/corpus/float3x2.exr", "wb").write(hdr + b"".join(struct.pack("<Q", o) for o in offsets) + b"".join(lines))
PY
[ -f "$out/fuzz_exr/corpus/seed.exr" ] || printf 'v/1\x01' > "$out/fuzz_exr/corpus/seed.exr"
for t in "${targets[@]}"; do
  echo "== $t: ${secs}s"
  mkdir -p "$out/$t/artifacts"
  t0=$(date +%s)
  touch "$out/$t/.run-start"
  ASAN_OPTIONS=detect_leaks=0 ./build-fuzz/tests/fuzz/$t "$out/$t/corpus" -max_total_time="$secs" -timeout=30 \
    -rss_limit_mb=2048 -max_len=65536 -artifact_prefix="$out/$t/artifacts/" -print_final_stats=1 \
    2>"$out/$t/log.txt" || echo "$t: FOUND A PROBLEM, see $out/$t/log.txt"
  grep -E "stat::number_of_executed_units|Done [0-9]+ runs" "$out/$t/log.txt" | tail -1
  # ledger of every run (UTC time, target, seconds run, runs done, crash/timeout/oom files this run wrote;
  # slow-unit files are not counted: on a loaded machine they are stalls, see out/fuzz/*/log.txt) for the
  # "fuzz time per target" report; sum it with: scripts/fuzz.sh --ledger
  runs=$(grep -oE "Done [0-9]+ runs" "$out/$t/log.txt" | tail -1 | grep -oE "[0-9]+" || echo 0)
  [ "${runs:-0}" -gt 0 ] || runs=$(grep -oE "number_of_executed_units: [0-9]+" "$out/$t/log.txt" | grep -oE "[0-9]+$" || echo 0)
  echo "$(date -u +%FT%TZ),$t,$(( $(date +%s) - t0 )),${runs:-0},$(find "$out/$t/artifacts" -newer "$out/$t/.run-start" \( -name 'crash-*' -o -name 'timeout-*' -o -name 'oom-*' -o -name 'leak-*' \) | wc -l)" >> "$out/ledger.csv"
done
