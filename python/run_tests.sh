#!/usr/bin/env bash
# The Python package's suite, from a clean checkout: a virtual environment with maturin, numpy,
# pytest and dask[distributed] from PyPI; the wheel built from python/ (pip's PEP 517 route, the
# one `pip install ./python` takes) and installed; the command-line binary built; then pytest:
# the functions against the CLI's --json and messages, 8 threads, `batch` against a serial CLI
# run, and `ratmotion.dask` on a LocalCluster of 2 worker processes with one killed mid-run.
#
# Environment: PYTHON (default python3), VENV (default python/.venv), CARGO_TARGET_DIR (default:
# the repository's target/, shared by the binary and the extension). `--fresh` deletes the virtual environment first.
set -euo pipefail
cd "$(dirname "$0")"
here=$(pwd)
repo=$(cd .. && pwd)
venv=${VENV:-$here/.venv}
if [[ "${1:-}" == "--fresh" ]]; then
  rm -rf "$venv" "$here/dist"
fi

echo "== python: virtual environment ($venv)"
if [[ ! -x "$venv/bin/python" ]]; then
  "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install -q --upgrade pip
"$venv/bin/python" -m pip install -q "maturin>=1.9.4,<2" numpy pytest "dask[distributed]"
"$venv/bin/python" --version
export PATH="$venv/bin:$PATH"  # maturin, for pip's build backend

echo "== python: the command-line binary (cargo build --release --locked)"
# One target folder for the binary and the extension: the library and its dependencies are
# built once (python/Cargo.lock starts from the root's lock, so the versions are the same).
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
(cd "$repo" && cargo build --release --locked)
export RATMOTION_BIN="$CARGO_TARGET_DIR/release/ratmotion"

echo "== python: the wheel (pip wheel ./python, maturin, abi3) and its install"
rm -rf "$here/dist"
"$venv/bin/python" -m pip wheel -q --no-build-isolation --no-deps -w "$here/dist" "$here"
ls "$here/dist"
"$venv/bin/python" -m pip install -q --force-reinstall --no-deps "$here"/dist/ratmotion-*.whl
# Run from the tests' folder so that `import ratmotion` is the installed wheel, not the source.
cd "$here/tests"
"$venv/bin/python" -c "import ratmotion, ratmotion.dask; print('ratmotion', ratmotion.__version__, ratmotion.__file__)"

echo "== python: pytest (API against the CLI, errors, 8 threads, batch, Dask)"
"$venv/bin/python" -m pytest -v -p no:cacheprovider "$here/tests"
