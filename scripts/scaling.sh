#!/usr/bin/env bash
# Scaling measurements for BENCHMARKS.md (release build; needs the anny wheel).
#   bash scripts/scaling.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/scaling}
mkdir -p "$out"
b=./target/release/bodyfit
cargo build --release --locked -q
S=fixtures/scans/S01
echo "## registration time against template size (S01, pose-only template model, S-SCAPE pose init + NRD)"
for n in 3250 6500 13000; do
  $b template --vertices $n -o "$out/t$n.npz" > /dev/null
  $b register --scan $S/scan.ply --scan-landmarks $S/scan.lnd --template "$out/t$n.npz" --components 0 \
    --subsample-factor 1 --out "$out/reg-t$n" | grep time | sed "s/^/template $n vertices, $n scan points: /"
done
echo "## registration time against scan size (6,500-vertex narrow model)"
for f in 1 2 3; do
  $b register --scan $S/scan.ply --scan-landmarks $S/scan.lnd --subsample-factor $f --out "$out/reg-f$f" \
    | grep time | sed "s/^/$((6500 * f)) scan points: /"
done
echo "## reconstruction time against frame resolution (F1..M3 of a recording, per subject)"
$b record --out "$out/v2" --kinect v2 --scans 0 > /dev/null
for rec in fixtures/kinect "$out/v2/kinect"; do
  for s in F1 M1; do
    $b reconstruct --front $rec/$s/front.png --back $rec/$s/back.png --out "$out/rec" > /dev/null
    python3 -c "import json,sys; r=json.load(open('$out/rec/report.json')); print('$rec/$s', r['timings_s'])"
  done
done
echo "## leave-one-out and specificity time against N (broad, 50 components, 1,000 samples)"
for n in 250 500 1000; do
  $b evaluate-model fixtures/models/broad.npz --population broad --n $n --samples 1000 --out "$out/stats$n" | grep "leave-one-out"
done
