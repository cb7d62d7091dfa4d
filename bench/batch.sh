#!/usr/bin/env bash
# 200 small jobs by `ratmotion batch --jobs 2` against 200 CLI calls in a shell loop, and the
# Dask runner on 2 workers against `batch --jobs 2`; writes bench/BATCH.md. The Dask part needs
# the Python package: it uses python/.venv (made by python/run_tests.sh) when it is there.
# `--smoke`: 20 jobs, one run each (no timing is asserted), writing bench/work/BATCH.smoke.md.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
(cd "$root" && cargo build --release --locked -q)
bin="${CARGO_TARGET_DIR:-$root/target}/release/ratmotion"
python="$root/python/.venv/bin/python"
[ -x "$python" ] || python=python3
if [ "${1:-}" = "--smoke" ]; then
  mkdir -p "$here/work"
  "$python" "$here/batch.py" "$bin" --runs 1 --jobs 20 --out "$here/work/BATCH.smoke.md"
else
  "$python" "$here/batch.py" "$bin"
fi
