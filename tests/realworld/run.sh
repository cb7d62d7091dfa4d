#!/usr/bin/env bash
# The real-world glTF suite (issue #11: skins, instances, morph targets, quantized and
# compressed meshes). Makes its inputs with real tools (Blender 3.4's glTF exporter, gltfpack,
# glTF-Transform's CLI, and hand-written documents), bakes each with ratmotion in linear and
# cubic, and checks every bake with `ratmotion verify`, the Khronos glTF-Validator (no error or
# warning the input did not have), three.js in Node playing the file (node world transforms,
# CPU-skinned vertices, instance transforms, against the exact motion within the tolerance), and
# preservation (everything the input had is in the output, byte for byte where bytes are
# concerned); two inputs must be refused with a one-line message. Then `reduce` re-keys dense
# bakes of five of them (quantized, skinned, instanced, morphed, a hierarchy with an animation of
# its own), checked by `verify --against`, the validator and three.js playing both files; and
# `reduce --player blender` re-keys Blender's export of a fast spin, which Blender itself then
# plays within the tolerance of three.js playing the input. Installs what it needs itself
# (Debian's blender and python3-numpy, the npm packages pinned by tests/realworld/package-lock.json). Prints one
# row per case and `N passed, N failed`; exits non-zero when any case fails.
#
#   bash tests/realworld/run.sh              (CI: builds target/release/ratmotion first)
#   SKIP_BUILD=1 bash tests/realworld/run.sh (uses the binary as it is)
#   REALWORLD_WORK=DIR ...                   (keeps inputs and outputs in DIR instead of a
#                                             temporary folder)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"

echo "== realworld: installing tools"
need_apt=()
command -v blender >/dev/null 2>&1 || need_apt+=(blender)
# Blender's glTF exporter imports numpy; Debian's blender uses the system's.
dpkg -s python3-numpy >/dev/null 2>&1 || need_apt+=(python3-numpy)
if [ ${#need_apt[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi
command -v node >/dev/null 2>&1 || { echo "realworld: node is missing"; exit 1; }
(cd "$here" && npm ci --no-audit --no-fund --loglevel=error)

if [ "${SKIP_BUILD:-0}" != 1 ]; then
  echo "== realworld: building ratmotion"
  (cd "$root" && cargo build --release --locked -q)
fi
[ -x "$root/target/release/ratmotion" ] || { echo "realworld: no $root/target/release/ratmotion"; exit 1; }

if [ -n "${REALWORLD_WORK:-}" ]; then
  work="$REALWORLD_WORK"
  rm -rf "$work"
  mkdir -p "$work"
else
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
fi

echo "== realworld: making inputs"
bash "$here/make_inputs.sh" "$work"

echo "== realworld: baking and checking"
node "$here/check.mjs" --root "$root" --work "$work" "$@"

echo "== realworld: the deep rigs as the tools wrote them today, through tests/suite/rigs.rs"
(cd "$root" && RATMOTION_RIGS="$work" cargo test --locked -q --test suite rigs:: -- --include-ignored)
