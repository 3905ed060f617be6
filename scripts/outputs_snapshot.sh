#!/usr/bin/env bash
# Run a fixed set of commands with one bodyfit binary and keep every output, so that a
# refactoring can be checked for unchanged outputs:
#   scripts/outputs_snapshot.sh BIN OUTDIR
#   python3 scripts/compare_outputs.py OLD_OUTDIR NEW_OUTDIR
# Needs the anny wheel (target/anny/ or $BODYFIT_ANNY_WHEEL) for the generated cases.
set -euo pipefail
BIN=$(realpath "$1"); OUT=$2
rm -rf "$OUT"; mkdir -p "$OUT"
run() { local name=$1; shift; "$BIN" "$@" >"$OUT/$name.stdout" 2>"$OUT/$name.stderr"; }
K=fixtures/kinect
run model_info model info fixtures/models/broad.npz --json
run synth model synth --components 8 --seed 3 -o "$OUT/synth.npz"
run pose model pose fixtures/models/broad.npz --shape-sd 2,-1 --angle left_elbow=60 -o "$OUT/posed.ply"
run export export-humanshape "$OUT/synth.npz" -o "$OUT/release-layout"
run import import-humanshape "$OUT/release-layout" -o "$OUT/reimported.npz"
run convert mesh convert "$OUT/posed.ply" "$OUT/posed.obj"
run meshinfo mesh info "$OUT/posed.obj"
run reconstruct reconstruct --front $K/F1/front.png --back $K/F1/back.png --out "$OUT/F1"
run reconstruct_lm reconstruct --front $K/F2/front.png --back $K/F2/back.png --landmarks-front $K/F2/front_landmarks.json --landmarks-back $K/F2/back_landmarks.json --components 20 --out "$OUT/F2"
run evaluate evaluate --fit "$OUT/F1" --scan $K/F1/laser/scan.ply --scan-landmarks $K/F1/laser/scan.lnd --truth $K/F1/truth_rest.ply --components 20 --out "$OUT/F1/eval"
run measure measure "$OUT/F1" --json "$OUT/measure.json"
run demo demo --out "$OUT/demo"
run validate validate --n 2 --out "$OUT/validate"
run preview preview $K/M1/back.exr -o "$OUT/preview.png"
run template template -o "$OUT/template.npz" --report "$OUT/template.json"
run population population --kind narrow --n 12 --seed 4 --out "$OUT/pop"
run learn learn --population narrow --n 40 --seed 1 --components 8 -o "$OUT/narrow.npz"
run holdout model holdout fixtures/models/broad.npz --population broad --n 10 --seed 777 --json "$OUT/holdout.json"
run evaluate_model evaluate-model fixtures/models/broad.npz --population broad --n 40 --seed 1 --max-k 10 --samples 20 --out "$OUT/stats"
run register register --scan fixtures/scans/S01/scan.ply --scan-landmarks fixtures/scans/S01/scan.lnd --truth fixtures/scans/S01/truth.ply --out "$OUT/reg"
run quality quality --registered "$OUT/reg/registered.ply" --scan fixtures/scans/S01/scan.ply --out "$OUT/quality"
sed "s#\([^ ]*\)#$PWD/fixtures/scans/\1#g" fixtures/scans/manifest.txt | head -3 >"$OUT/manifest.txt"
run batch register-batch "$OUT/manifest.txt" --out "$OUT/batch"
run bootstrap bootstrap "$OUT/manifest.txt" --passes 1 --out "$OUT/bootstrap"
run normalize normalize "$OUT/reg/registered.ply" --out "$OUT/normalized"
echo "snapshot in $OUT"
