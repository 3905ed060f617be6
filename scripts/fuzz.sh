#!/usr/bin/env bash
# Fuzz every parser with libFuzzer (cargo fuzz), seeded from the fixtures.
#
#   [JOBS=2] bash scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (default: 600 s, all targets)
#
# Needs cargo-fuzz (`cargo install cargo-fuzz --locked`); the stable toolchain is used with
# RUSTC_BOOTSTRAP=1 for the sanitizer flags. Crashes and timeouts are written to
# fuzz/artifacts/TARGET/; turn each into a regression test (tests/fuzz_regressions.rs).
# Prints, per target: runs, executions per second, corpus size, crashes.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-600}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(depth_png depth_exr ply obj lnd landmarks_json model_dat mat5 model_npz intrinsics template_landmarks)
fi
export RUSTC_BOOTSTRAP=1
cargo build --release --locked -q
cargo fuzz build -O >/dev/null
# Seeds: fixtures, plus small files made here (fuzzing is faster on small inputs).
seeds=target/fuzz-seeds
rm -rf "$seeds" && mkdir -p "$seeds"
./target/release/bodyfit model synth --components 3 -o "$seeds/synth.npz" >/dev/null
./target/release/bodyfit export-humanshape "$seeds/synth.npz" -o "$seeds/release" >/dev/null
./target/release/bodyfit model pose "$seeds/synth.npz" -o "$seeds/posed.ply" >/dev/null
./target/release/bodyfit mesh convert "$seeds/posed.ply" "$seeds/posed_ascii.ply" --ascii >/dev/null
./target/release/bodyfit mesh convert "$seeds/posed.ply" "$seeds/posed.obj" >/dev/null
python3 - "$seeds" <<'PY'
import struct, sys, zlib
d = sys.argv[1]
def png16(w, h):
    raw = b"".join(b"\0" + b"".join(struct.pack(">H", 1000 + 37 * ((x * y) % 50)) for x in range(w)) for y in range(h))
    chunk = lambda t, b: struct.pack(">I", len(b)) + t + b + struct.pack(">I", zlib.crc32(t + b) & 0xffffffff)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0)) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
open(f"{d}/tiny.png", "wb").write(png16(8, 6))
open(f"{d}/tri.ply", "w").write("ply\nformat ascii 1.0\ncomment units: mm\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
open(f"{d}/tri.obj", "w").write("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf -1 -2 -3\n")
open(f"{d}/tpl.json", "w").write('{"Sellion": 12, "Crotch": 4000}')
PY
mkdir -p fuzz/corpus
seed() { mkdir -p "fuzz/corpus/$1"; shift; for f in "$@"; do cp "$f" "fuzz/corpus/${t}/$(basename "$f")" 2>/dev/null || true; done; }
for t in "${targets[@]}"; do
  case $t in
    depth_png) seed $t "$seeds/tiny.png" fixtures/kinect/F1/front.png ;;
    depth_exr) seed $t fixtures/kinect/F1/front.exr ;;
    ply) seed $t "$seeds/tri.ply" "$seeds/posed_ascii.ply" "$seeds/posed.ply" ;;
    obj) seed $t "$seeds/tri.obj" "$seeds/posed.obj" ;;
    lnd) seed $t fixtures/scans/S01/scan.lnd ;;
    landmarks_json) seed $t fixtures/scans/S01/landmarks.json ;;
    model_dat) seed $t "$seeds/release/model.dat" ;;
    mat5) seed $t "$seeds"/release/*.mat ;;
    model_npz) seed $t "$seeds/synth.npz" ;;
    intrinsics) seed $t fixtures/kinect/F1/intrinsics.json ;;
    template_landmarks) seed $t "$seeds/tpl.json" ;;
    *) echo "unknown target $t" >&2; exit 2 ;;
  esac
done
# Run the targets in $JOBS parallel lanes (default 1), each target single-threaded.
jobs=${JOBS:-1}
run_one() {
  local t=$1 log=target/fuzz-$1.log rc
  set +e
  cargo fuzz run -O "$t" "fuzz/corpus/$t" -- -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 > "$log" 2>&1
  rc=$?
  set -e
  local runs eps corpus crashes
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || echo 0)
  eps=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || echo 0)
  corpus=$(ls "fuzz/corpus/$t" | wc -l)
  crashes=$(ls "fuzz/artifacts/$t" 2>/dev/null | wc -l)
  printf "%-20s %10s %10s %10s %8s %6s\n" "$t" "$runs" "$eps" "$corpus" "$crashes" "$rc" > "target/fuzz-$t.summary"
}
for lane in $(seq 0 $((jobs - 1))); do
  (
    k=0
    for t in "${targets[@]}"; do
      if [ $((k % jobs)) -eq "$lane" ]; then run_one "$t"; fi
      k=$((k + 1))
    done
  ) &
done
wait
printf "%-20s %10s %10s %10s %8s %6s\n" target runs exec/s corpus crashes exit
status=0
for t in "${targets[@]}"; do
  cat "target/fuzz-$t.summary"
  [ "$(awk '{print $6}' "target/fuzz-$t.summary")" = "0" ] || status=1
done
exit $status
