#!/usr/bin/env bash
# Regenerate fixtures/models/{broad,narrow}.npz byte for byte (seeded; about 60 s on 2 cores, the held-out curves about as long).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch_anny.sh
cargo build --release --locked -q
./target/release/bodyfit learn --population ansur --n 1060 --seed 1 --components 100 --learn-joints -o fixtures/models/broad.npz
./target/release/bodyfit learn --population narrow --n 111 --seed 1 --components 50 -o fixtures/models/narrow.npz
./target/release/bodyfit template -o target/template.npz --report fixtures/models/template_report.json
# Held-out curves: broad.npz on ANSUR people it was not learned from (every fifth solved
# person), narrow.npz on broad bodies of another seed.
for posed in "" --posed; do
  ./target/release/bodyfit model holdout fixtures/models/broad.npz --population ansur-heldout --n 100 --seed 777 $posed \
    --json fixtures/models/holdout${posed:+_posed}_broad.json >/dev/null
  ./target/release/bodyfit model holdout fixtures/models/narrow.npz --population broad --n 100 --seed 777 $posed \
    --json fixtures/models/holdout${posed:+_posed}_narrow.json >/dev/null
done
