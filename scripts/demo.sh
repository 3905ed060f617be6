#!/usr/bin/env bash
# The best end-to-end run that exists today (the depth pipeline of issue 5 is not in yet):
# build, write the procedural test model, inspect it, pose it, and round-trip it through the
# authors' release layout. Outputs go to target/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -q
bf=./target/release/bodyfit
out=target/demo
mkdir -p "$out"
$bf model synth --components 50 -o "$out/synth.npz"
$bf model info "$out/synth.npz"
$bf model pose "$out/synth.npz" --shape-sd 2,-1,0.5 --angle left_elbow=60 --angle right_shoulder_x=-40 -o "$out/posed.ply"
$bf export-humanshape "$out/synth.npz" -o "$out/release"
$bf import-humanshape "$out/release" -o "$out/reimported.npz"
$bf bench --quick
