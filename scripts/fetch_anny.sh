#!/usr/bin/env bash
# Fetch the pinned anny wheel (the CC0 MakeHuman assets) into target/anny/ and check its
# sha256. Idempotent: an existing file with the right checksum is kept.
set -euo pipefail
cd "$(dirname "$0")/.."
want=bad70bdc2be0dfa9880d60129c3a1339678f08f493184f637dc2825c3e27b8d2
dir=target/anny
whl=$dir/anny-0.6.2-py3-none-any.whl
mkdir -p "$dir"
if [ -f "$whl" ] && echo "$want  $whl" | sha256sum -c --quiet 2>/dev/null; then
  exit 0
fi
rm -f "$whl"
python3 -m pip download --disable-pip-version-check -q --no-deps --only-binary=:all: anny==0.6.2 -d "$dir"
echo "$want  $whl" | sha256sum -c --quiet || { echo "fetch_anny.sh: checksum mismatch for $whl" >&2; rm -f "$whl"; exit 1; }
echo "fetched $whl"
