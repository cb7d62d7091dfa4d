#!/usr/bin/env bash
# Makes the deep rigs of issue #24 with real tools, into DIR (default: fixtures/rigs, where they
# are committed so that `cargo test` needs no Blender):
#   walk24.glb, walk60.glb       Blender 3.4's export of blender_rig.py's 34-joint walk, every
#                                frame sampled ("Always Sample Animations") at 24 and 60 fps;
#   walk24_gltfpack.glb          gltfpack's default output of walk24.glb (quantized mesh, keys
#                                resampled, 16-bit rotations, shared key times);
#   walk24_gltf_transform.glb    `gltf-transform copy` of walk24.glb (every animation accessor
#                                packed into one buffer view);
#   walk24_gltfpack_af0.glb,     `gltfpack -af 0 -noq -kn -km` of walk24.glb and walk60.glb (every
#   walk60_gltfpack_af0.glb      key kept, 16-bit rotations, shared key times): the bytes that
#                                `reduce --rotations short` is measured against.
# tests/suite/rigs.rs derives the rest (rotations with 3 decimals, int8 and int16 rotations) following
# the glTF specification. Expects `npm ci` to have run in tests/realworld.
#
#   bash tests/realworld/make_rigs.sh [DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-$root/fixtures/rigs}"
mkdir -p "$out"
bin="$here/node_modules/.bin"
for fps in 24 60; do
  blender --background --factory-startup --python-exit-code 1 \
    --python "$here/blender_rig.py" -- "$out/walk$fps.glb" "$fps" >"$out/.blender_rig.log" 2>&1 ||
    { tail -n 30 "$out/.blender_rig.log" >&2; exit 1; }
  grep '^blender_rig:' "$out/.blender_rig.log"
done
rm -f "$out/.blender_rig.log"
"$bin/gltfpack" -i "$out/walk24.glb" -o "$out/walk24_gltfpack.glb" >/dev/null
"$bin/gltf-transform" copy "$out/walk24.glb" "$out/walk24_gltf_transform.glb" >/dev/null
for fps in 24 60; do
  "$bin/gltfpack" -i "$out/walk$fps.glb" -o "$out/walk${fps}_gltfpack_af0.glb" -af 0 -noq -kn -km >/dev/null
done
ls -l "$out"
