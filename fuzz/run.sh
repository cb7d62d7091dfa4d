#!/usr/bin/env bash
# Fuzz every target for a while: `bash fuzz/run.sh SECONDS`, or `bash fuzz/run.sh smoke` (CI:
# a fixed seed and a fixed number of runs from the seed corpus alone, so that CI repeats
# exactly what was run before landing).
# Installs cargo-fuzz from crates.io when missing; runs the stable toolchain's libFuzzer build
# with RUSTC_BOOTSTRAP=1 (cargo fuzz needs nightly-only flags). Crashes land in
# fuzz/artifacts/TARGET/ and fail the run; each becomes a regression test in tests/suite/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
mode="${1:-smoke}"
if [ "$mode" = smoke ]; then
  corpus=corpus_smoke
  limits=(-seed=1 -runs=3000)
  rm -rf "$here/$corpus"
else
  corpus=corpus
  limits=(-max_total_time="$mode")
fi
export RUSTC_BOOTSTRAP=1
command -v cargo-fuzz >/dev/null 2>&1 || cargo install cargo-fuzz --locked --quiet
cd "$here"
# Seeds: the fixture specs and meshes.
mkdir -p "$corpus/spec" "$corpus/bake_verify" "$corpus/obj" "$corpus/gltf" "$corpus/reduce"
for f in ../fixtures/paper/*.json ../fixtures/hierarchy_targets.json ../bench/specs/*.json; do
  cp "$f" "$corpus/spec/"
  { printf '\0'; cat "$f"; } >"$corpus/bake_verify/0_$(basename "$f")"
  { printf '\1'; cat "$f"; } >"$corpus/bake_verify/1_$(basename "$f")"
done
cp ../tests/bad/*.json seeds/spec/*.json "$corpus/spec/"
head -c 20000 ../fixtures/teapot.obj >"$corpus/obj/teapot_head.obj"
cp ../tests/bad/*.obj "$corpus/obj/"
cp ../fixtures/hierarchy.glb ../tests/bad/*.glb "$corpus/gltf/"
# Real-world seeds (issue #11), made by tests/realworld/make_inputs.sh: Blender's skinned and
# shape-key exports, gltfpack's quantized and meshopt outputs, glTF-Transform's Draco, and
# hand-written instancing, quantization and a required texture extension.
cp seeds/gltf/*.glb "$corpus/gltf/"
# Animations other tools write (issue #25): Blender's rig, STEP, shape keys and scale, the
# hand-made one-key, 8/16-bit, sparse, sign-flipping, far and KHR_animation_pointer files, every
# malformed one of tests/bad/, and textures whose image an extension supplies.
cp ../fixtures/animations/*.gltf ../fixtures/animations/*.glb ../tests/bad/anim_*.gltf \
  ../fixtures/textures/*.glb "$corpus/gltf/"
# Animated files for reduce: ratmotion's bakes of the hierarchy (adaptive and dense at 24 fps),
# the test's circle beside a swing, gltfpack's meshopt-compressed keys, the hierarchy itself.
cp seeds/reduce/*.glb seeds/gltf/fig5_dense60_gltfpack_cc.glb ../fixtures/hierarchy.glb "$corpus/reduce/"
cp ../fixtures/animations/*.gltf ../fixtures/animations/*.glb ../tests/bad/anim_*.gltf "$corpus/reduce/"
cargo fuzz build --release --debug-assertions 2>&1 | tail -1
status=0
for t in spec obj gltf bake_verify reduce; do
  echo "== fuzz $t ($mode)"
  if ! cargo fuzz run --release --debug-assertions "$t" "$corpus/$t" -- "${limits[@]}" -max_len=65536 -rss_limit_mb=4096 2>"$here/$t.log"; then
    status=1
    echo "fuzz $t FAILED: see fuzz/artifacts/$t"
    tail -30 "$here/$t.log"
  fi
  grep -E "^#[0-9]+.*(DONE|pulse)" "$here/$t.log" | tail -1 || true
done
exit $status
