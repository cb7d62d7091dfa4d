#!/usr/bin/env bash
# The performance comparison: ratmotion against the tools users would pick instead, each
# measured side by side in one run, reported as medians and ratios in bench/RESULTS.md.
# Installs its peers itself (npm, apt). `--smoke`: a few iterations of everything, for CI
# (no timing is asserted anywhere).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
smoke=0
[ "${1:-}" = "--smoke" ] && smoke=1
work="$here/work"
mkdir -p "$work"

echo "== bench: installing peers"
need=()
command -v assimp >/dev/null 2>&1 || need+=(assimp-utils)
[ -x /usr/bin/time ] || need+=(time)
if [ ${#need[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${need[@]}" >/dev/null
fi
(cd "$here" && npm ci --no-audit --no-fund --loglevel=error)
(cd "$root" && cargo build --release --locked -q)
bin="$root/target/release/ratmotion"

echo "== bench: pose evaluation (criterion)"
if [ $smoke = 1 ]; then
  (cd "$root" && cargo bench --locked --features bench --bench poses -- --warm-up-time 0.1 --measurement-time 0.2 --sample-size 10 >"$work/poses.txt")
else
  (cd "$root" && cargo bench --locked --features bench --bench poses >"$work/poses.txt")
fi

echo "== bench: keys per tolerance and growth"
if [ $smoke = 1 ]; then
  (cd "$root" && cargo bench --locked --bench keys -- --smoke >"$work/keys.txt")
else
  (cd "$root" && cargo bench --locked --bench keys >"$work/keys.txt")
fi

echo "== bench: re-keying existing animations against gltfpack and gltf-transform (bench/reduce.py)"
if [ $smoke = 1 ]; then
  python3 "$here/reduce.py" "$bin" --smoke >"$work/reduce.txt"
else
  python3 "$here/reduce.py" "$bin" >"$work/reduce.txt"
fi

echo "== bench: the best split of the tolerance over a rig, for LINEAR keys (bench/shares.py)"
if [ $smoke = 1 ]; then
  python3 "$here/shares.py" "$bin" "$root/fixtures/animations/rig.glb" >"$work/shares.md"
else
  : >"$work/shares.md"
  rigs=("$root/fixtures/rigs/walk24.glb" "$root/fixtures/rigs/walk60.glb")
  # Blender's armatures, where bench/reduce.py had Blender export them in this run.
  if command -v blender >/dev/null; then
    rigs+=("$work/reduce/blender_24.glb" "$work/reduce/blender_60.glb")
  fi
  for rig in "${rigs[@]}"; do
    [ -f "$rig" ] || continue
    python3 "$here/shares.py" "$bin" "$rig" >>"$work/shares.md"
    echo >>"$work/shares.md"
  done
fi

echo "== bench: gltf-transform resample on the dense 240 fps bakes"
python3 - "$work/keys.json" <<'PY' >"$work/resample_jobs.txt"
import json, sys
for c in json.load(open(sys.argv[1]))["cases"]:
    print(c["case"], c["dense240"], c["spec"])
PY
: >"$work/resample.txt"
while read -r name dense spec; do
  out="$work/${name}_resampled.glb"
  (cd "$here" && npx --no-install gltf-transform resample "$dense" "$out" >/dev/null 2>&1)
  keys=$("$bin" info "$out" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); print(max(c["keys"] for a in d["animations"] for c in a["channels"]))')
  err=$("$bin" verify "$out" --motion "$spec" --input "$root/fixtures/teapot.obj" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["max_error"])' || true)
  echo "$name $keys $err" >>"$work/resample.txt"
done <"$work/resample_jobs.txt"

measure() { # label, command...: wall seconds and peak RSS in MB, via GNU time
  local label=$1; shift
  /usr/bin/time -v -o "$work/time.txt" "$@" >/dev/null 2>"$work/stderr.txt" || { echo "$label failed: $(tail -3 "$work/stderr.txt")"; return 1; }
  python3 - "$label" "$work/time.txt" <<'PY'
import re, sys
t = open(sys.argv[2]).read()
wall = re.search(r"Elapsed \(wall clock\) time .*: (?:(\d+):)?(\d+):([\d.]+)", t)
h, m, s = wall.groups()
secs = int(h or 0) * 3600 + int(m) * 60 + float(s)
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
print(f"{sys.argv[1]} {secs:.3f} {rss:.1f}")
PY
}

median3() { # label, command...: the run with the median wall time of three
  local label=$1; shift
  for k in 1 2 3; do measure "$label" "$@"; done | sort -k2 -n | sed -n 2p
}

if [ $smoke = 1 ]; then
  echo "== bench: (smoke) large-file comparisons skipped"
  : >"$work/large.txt"
else
  echo "== bench: generating the 1M-triangle OBJ and the 300 MB GLB"
  [ -s "$work/big.obj" ] && [ -s "$work/big.glb" ] || python3 "$here/gen_inputs.py" "$work"
  : >"$work/large.txt"
  median3 "ratmotion_obj" "$bin" bake "$work/big.obj" --motion "$root/fixtures/paper/fig5.json" -o "$work/big_rm.glb" --quiet >>"$work/large.txt"
  median3 "assimp_obj" assimp export "$work/big.obj" "$work/big_assimp.glb" -fglb2 >>"$work/large.txt"
  median3 "obj2gltf_obj" "$here/node_modules/.bin/obj2gltf" -i "$work/big.obj" -o "$work/big_obj2gltf.glb" >>"$work/large.txt"
  median3 "cp_glb" cp "$work/big.glb" "$work/big_copy.glb" >>"$work/large.txt"
  median3 "cat_glb" sh -c "cat '$work/big.glb' > '$work/big_copy.glb'" >>"$work/large.txt"
  # The same durability as ratmotion's write (synced before it is renamed into place).
  median3 "cp_sync_glb" sh -c "cp '$work/big.glb' '$work/big_copy.glb' && sync '$work/big_copy.glb'" >>"$work/large.txt"
  median3 "ratmotion_glb" "$bin" bake "$work/big.glb" --motion "$root/fixtures/paper/fig5.json" -o "$work/big_baked.glb" --quiet >>"$work/large.txt"
  ls -l "$work/big.obj" "$work/big.glb" | awk '{print "size", $9, $5}' >>"$work/large.txt"
fi

results="$here/RESULTS.md"
[ $smoke = 1 ] && results="$work/RESULTS.smoke.md"  # a smoke run keeps the committed table
python3 "$here/report.py" "$work" "$root" >"$results"
echo "== bench: wrote ${results#"$root"/}"
cat "$results"
