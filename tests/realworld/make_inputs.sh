#!/usr/bin/env bash
# Makes every input of the real-world suite (issue #11) into WORK, with real tools only:
#   Blender 3.4 (blender_make.py): teapot.glb (the repository's OBJ teapot through Blender's
#     OBJ importer and glTF exporter), skinned.glb (armature + skinned tube), morph.glb (shape
#     keys with non-zero values), spinner.glb (a box turning 30 degrees a frame, sampled);
#   gltfpack (npm, pinned): teapot_gltfpack.glb (its default: KHR_mesh_quantization) and
#     teapot_gltfpack_cc.glb (-cc: EXT_meshopt_compression on top);
#   glTF-Transform's CLI (npm, pinned): teapot_gt_quantize.glb, teapot_gt_meshopt.glb,
#     teapot_gt_draco.glb;
#   handmade.mjs: instancing.glb, two_scenes.gltf, no_scenes.gltf, texture_transform.glb,
#     data_uri_png.gltf, made_up.gltf;
#   and a copy of the repository's fixtures/hierarchy.glb (camera, matrix node, an animation).
# Expects `npm ci` to have run in tests/realworld.
#
#   bash make_inputs.sh WORK
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
work="${1:?usage: make_inputs.sh WORK}"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
bin="$here/node_modules/.bin"

echo "make_inputs: Blender exports"
log="$work/blender_make.log"
if ! blender --background --factory-startup --python-exit-code 1 \
    --python "$here/blender_make.py" -- "$root/fixtures/teapot.obj" "$work" >"$log" 2>&1; then
  tail -n 40 "$log" >&2
  echo "make_inputs: blender failed (log: $log)" >&2
  exit 1
fi
grep '^blender_make:' "$log"
# A rig animation as Blender exports it, sampled at every frame ("Always Sample Animations"):
# the bones' held translations and scales are channels too (the benchmark's input, at 24 fps).
if ! blender --background --factory-startup --python-exit-code 1 \
    --python "$root/bench/blender_anim.py" -- "$work/rig_sampled.glb" 24 >>"$log" 2>&1; then
  tail -n 40 "$log" >&2
  echo "make_inputs: blender (sampled rig) failed (log: $log)" >&2
  exit 1
fi
grep '^blender_anim:' "$log"
# The deep rig of issue #24 (34 joints, 24 and 60 fps) and gltfpack's and glTF-Transform's
# outputs of it.
bash "$here/make_rigs.sh" "$work" >/dev/null

echo "make_inputs: gltfpack $("$bin/gltfpack" -h 2>&1 | head -n 1 | awk '{print $2}')"
"$bin/gltfpack" -i "$work/teapot.glb" -o "$work/teapot_gltfpack.glb"
"$bin/gltfpack" -i "$work/teapot.glb" -o "$work/teapot_gltfpack_cc.glb" -cc

echo "make_inputs: glTF-Transform $("$bin/gltf-transform" --version 2>/dev/null | tail -n 1)"
"$bin/gltf-transform" quantize "$work/teapot.glb" "$work/teapot_gt_quantize.glb" >/dev/null
"$bin/gltf-transform" meshopt "$work/teapot.glb" "$work/teapot_gt_meshopt.glb" >/dev/null
"$bin/gltf-transform" draco "$work/teapot.glb" "$work/teapot_gt_draco.glb" >/dev/null

echo "make_inputs: hand-written documents"
node "$here/handmade.mjs" "$work"
cp "$root/fixtures/hierarchy.glb" "$work/hierarchy.glb"

for f in walk24 walk60 walk24_gltfpack walk24_gltf_transform teapot skinned morph teapot_gltfpack teapot_gltfpack_cc teapot_gt_quantize teapot_gt_meshopt \
    teapot_gt_draco instancing texture_transform hierarchy; do
  [ -s "$work/$f.glb" ] || { echo "make_inputs: $f.glb was not made" >&2; exit 1; }
done
for f in two_scenes no_scenes data_uri_png made_up; do
  [ -s "$work/$f.gltf" ] || { echo "make_inputs: $f.gltf was not made" >&2; exit 1; }
done
echo "make_inputs: done ($(ls "$work" | wc -l) files in $work)"
