#!/usr/bin/env bash
# The test command (README, .ci/run): fetch the pinned anny wheel (the MakeHuman assets the
# population tests read); set up target/pyenv with pinned numpy, maturin, pytest and Pillow;
# write numpy's own .npy/.npz cases; run the Rust test suite in release mode; check that
# numpy.load reads bodyfit's model files; build and install the Python package
# (`pip install .`, maturin) and run its tests against the CLI.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch_anny.sh
if [ ! -x target/pyenv/bin/python ]; then
  python3 -m venv target/pyenv
fi
target/pyenv/bin/pip install -q --disable-pip-version-check \
  numpy==2.2.6 maturin==1.16.0 pytest==9.2.0 pillow==13.0.0
target/pyenv/bin/python scripts/numpy_cases.py target/numpy-cases fixtures/models/broad.npz
BODYFIT_NUMPY_CASES="$PWD/target/numpy-cases" cargo test --release --locked
cargo build --release --locked
./target/release/bodyfit model synth --components 20 -o target/check-model.npz
target/pyenv/bin/python scripts/check_npz.py target/check-model.npz
# The Python package, built from the repository as a user installs it (maturin from the venv).
PATH="$PWD/target/pyenv/bin:$PATH" target/pyenv/bin/pip install -q --disable-pip-version-check \
  --no-build-isolation --force-reinstall --no-deps .
(cd target && BODYFIT_BIN="$PWD/release/bodyfit" pyenv/bin/python -m pytest -q ../python/tests)
echo "scripts/test.sh: all checks passed"
