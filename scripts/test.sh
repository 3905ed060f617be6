#!/usr/bin/env bash
# The test command (README, .ci/run): fetch the pinned anny wheel (the MakeHuman assets the
# population tests read), write numpy's own .npy/.npz cases with the pinned numpy (installed
# into target/pyenv), run the Rust test suite in release mode, then check that numpy.load
# reads bodyfit's model files.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch_anny.sh
if [ ! -x target/pyenv/bin/python ]; then
  python3 -m venv target/pyenv
  target/pyenv/bin/pip install -q --disable-pip-version-check numpy==2.2.6
fi
target/pyenv/bin/python scripts/numpy_cases.py target/numpy-cases fixtures/models/broad.npz
BODYFIT_NUMPY_CASES="$PWD/target/numpy-cases" cargo test --release --locked
cargo build --release --locked
./target/release/bodyfit model synth --components 20 -o target/check-model.npz
target/pyenv/bin/python scripts/check_npz.py target/check-model.npz
echo "scripts/test.sh: all checks passed"
