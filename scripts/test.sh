#!/usr/bin/env bash
# The test command (README, .ci/run): fetch the pinned anny wheel (the MakeHuman assets the
# population tests read), run the Rust test suite in release mode, then check that numpy.load
# reads bodyfit's model files (numpy pinned, installed into target/pyenv).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch_anny.sh
cargo test --release --locked
cargo build --release --locked
./target/release/bodyfit model synth --components 20 -o target/check-model.npz
if [ ! -x target/pyenv/bin/python ]; then
  python3 -m venv target/pyenv
  target/pyenv/bin/pip install -q --disable-pip-version-check numpy==2.2.6
fi
target/pyenv/bin/python scripts/check_npz.py target/check-model.npz
echo "scripts/test.sh: all checks passed"
