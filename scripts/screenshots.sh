#!/usr/bin/env bash
# Screenshots of the viewer's main views under Xvfb (Mesa software GL) into docs/screenshots/,
# and the orbit frame rate of a 6.5k-vertex mesh with a 200k-point cloud.
#
#   bash scripts/screenshots.sh            # needs: apt install xvfb xauth libgl1-mesa-dri libegl1
#
# Results it views are made first under target/shots/ (reconstruct + evaluate of F1, a
# registration of S01, a one-pass bootstrap of three scans).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
B=target/release/bodyfit
S=target/shots
OUT=docs/screenshots
mkdir -p "$S" "$OUT"
if [ ! -f "$S/F1/eval/report.json" ]; then
  $B reconstruct --front fixtures/kinect/F1/front.png --back fixtures/kinect/F1/back.png --out "$S/F1/fit"
  $B evaluate --fit "$S/F1/fit" --scan fixtures/kinect/F1/laser/scan.ply \
    --scan-landmarks fixtures/kinect/F1/laser/scan.lnd --out "$S/F1/eval"
fi
if [ ! -f "$S/reg/S01/report.json" ]; then
  $B register --scan fixtures/scans/S01/scan.ply --scan-landmarks fixtures/scans/S01/scan.lnd \
    --truth fixtures/scans/S01/truth.ply --out "$S/reg/S01"
fi
if [ ! -f "$S/bootstrap/pass-1/pass.json" ]; then
  for i in 01 02 03; do
    echo "../../fixtures/scans/S$i/scan.ply ../../fixtures/scans/S$i/scan.lnd ../../fixtures/scans/S$i/truth.ply"
  done > "$S/manifest.txt"
  $B bootstrap "$S/manifest.txt" --passes 1 --out "$S/bootstrap"
fi
shot() { # NAME ARGS...
  local name=$1
  shift
  xvfb-run -a -s "-screen 0 1400x900x24" $B view "$@" --size 1280x800 --screenshot "$OUT/$name.png"
}
shot reconstruct_3d "$S/F1"
shot reconstruct_depth "$S/F1" --tab depth
shot evaluate_curve "$S/F1" --tab curve
shot evaluate_errors "$S/F1/eval"
shot register "$S/reg/S01"
shot model_explorer fixtures/models/broad.npz
shot review "$S/bootstrap" --review
# The frame rate while orbiting: the 6.5k-vertex mesh + 200k points, at two window sizes, with
# and without the half-resolution rendering while the camera moves; and the mesh alone, close
# to the ceiling of the window system (egui + glow on Mesa llvmpipe under Xvfb).
orbit() { # LABEL ARGS...
  local label=$1
  shift
  printf '%-52s ' "$label"
  xvfb-run -a -s "-screen 0 1400x900x24" $B view fixtures/models/broad.npz --orbit-seconds 8 "$@"
}
{
  orbit "1280x800, 200k points, half resolution moving" --bench-points 200000 --size 1280x800
  orbit "1280x800, 200k points, full resolution" --bench-points 200000 --size 1280x800 --full-resolution
  orbit "800x600, 200k points, half resolution moving" --bench-points 200000 --size 800x600
  orbit "1280x800, 6.5k mesh only (near the window ceiling)" --bench-points 1 --size 1280x800
  orbit "800x600, 6.5k mesh only (near the window ceiling)" --bench-points 1 --size 800x600
} | tee "$S/orbit.txt"
