#!/usr/bin/env bash
# Regenerate fixtures/models/{broad,narrow}.npz byte for byte (seeded; about 100 s on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch_anny.sh
cargo build --release --locked -q
./target/release/bodyfit learn --population broad --n 2000 --seed 1 --components 100 --learn-joints -o fixtures/models/broad.npz
./target/release/bodyfit learn --population narrow --n 111 --seed 1 --components 50 -o fixtures/models/narrow.npz
./target/release/bodyfit template -o target/template.npz --report fixtures/models/template_report.json
