#!/usr/bin/env bash
# The interop suite: bakes a matrix of files with ratmotion and has real consumers play them
# back (the Khronos glTF-Validator, three.js in Node, Blender, three.js in headless Chromium),
# comparing every played pose with the exact one. Installs what it needs itself; a missing
# client is a failure, never a skip.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"

echo "== interop: installing clients"
need_apt=()
command -v blender >/dev/null 2>&1 || need_apt+=(blender)
python3 -c 'import sys' >/dev/null 2>&1 || true
dpkg -s python3-numpy >/dev/null 2>&1 || need_apt+=(python3-numpy)
[ -x /usr/bin/chromium ] || need_apt+=(chromium)
if [ ${#need_apt[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi
command -v node >/dev/null 2>&1 || { echo "interop: node is missing"; exit 1; }
(cd "$here" && npm ci --no-audit --no-fund --loglevel=error)

echo "== interop: building ratmotion"
(cd "$root" && cargo build --release --locked -q)

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
node "$here/run.mjs" --root "$root" --work "$work" "$@"
