#!/usr/bin/env bash
# Writes the outputs that README.md and docs/*.md show, by running the release binary on the
# fixtures: what `bake`, `verify`, `info`, `reduce`, `fit`, `frames` and `trajectory` print,
# the fixture specs the pages quote, and an error message. Each goes between the markers
# `<!-- begin make_examples.sh: NAME -->` and `<!-- end make_examples.sh: NAME -->` of its
# page (docs/splice.py), so no output or figure there is typed by hand. It also runs every
# line of the README's "One example per command" block and fails if one fails.
#
# `--check` writes nothing and fails, with a diff, where a page does not hold what the binary
# prints now; CI runs it after the README's main job.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
check=()
if [ "${1:-}" = "--check" ]; then
  check=(--check)
fi

cargo build --release --locked -q
bin="${CARGO_TARGET_DIR:-$root/target}/release/ratmotion"
case "$bin" in /*) ;; *) bin="$root/$bin" ;; esac

# The commands run in a folder of their own, with the repository's fixtures beside them, so
# that the paths they print are the ones the pages show.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
ln -s "$root/fixtures" "$work/fixtures"
ln -s "$root/tests" "$work/tests"
blocks="$work/.blocks"
mkdir "$blocks"
failed=0

# run NAME ARGS...: appends `$ ratmotion ARGS` and what it prints (standard output, then
# standard error) to block NAME; a non-zero exit is shown as `(exit N)`.
run() {
  local name=$1
  shift
  local out err code=0
  out=$(cd "$work" && "$bin" "$@" 2>"$work/.err") || code=$?
  err=$(cat "$work/.err")
  {
    printf '$ ratmotion %s\n' "$*"
    if [ -n "$out" ]; then printf '%s\n' "$out"; fi
    if [ -n "$err" ]; then printf '%s\n' "$err"; fi
    if [ "$code" -ne 0 ]; then printf '(exit %s)\n' "$code"; fi
  } >>"$blocks/$name"
}
# run_json NAME ARGS...: as `run`, for a command that prints JSON, shown indented with arrays of
# numbers on one line (the values exactly as printed).
run_json() {
  local name=$1
  shift
  printf '$ ratmotion %s\n' "$*" >>"$blocks/$name"
  (cd "$work" && "$bin" "$@") | python3 -c '
import json, sys
class Num(str):
    pass
def scalar(x):
    return str(x) if isinstance(x, Num) else json.dumps(x)
def show(v, ind):
    pad = "  " * ind
    if isinstance(v, list) and all(not isinstance(x, (list, dict)) for x in v):
        return "[" + ", ".join(scalar(x) for x in v) + "]"
    if isinstance(v, list):
        return "[\n" + ",\n".join(pad + "  " + show(x, ind + 1) for x in v) + "\n" + pad + "]"
    if isinstance(v, dict):
        items = [pad + "  " + json.dumps(k) + ": " + show(x, ind + 1) for k, x in v.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    return scalar(v)
print(show(json.loads(sys.stdin.read(), parse_float=Num, parse_int=Num), 0))
' >>"$blocks/$name"
}
# quiet ARGS...: runs a command whose output no page shows (making an input).
quiet() {
  (cd "$work" && "$bin" "$@" >/dev/null)
}
fence() { # NAME LANG: the block as a fenced code block
  printf '```%s\n' "$2"
  cat "$blocks/$1"
  printf '```\n'
}
splice() { # FILE NAME LANG
  if ! fence "$2" "$3" | python3 docs/splice.py "${check[@]}" "$1" "$2"; then
    failed=1
  fi
}

run readme-bake bake fixtures/teapot.obj --motion fixtures/paper/fig5.json -o teapot.glb
run bake-targets bake fixtures/hierarchy.gltf --motion fixtures/hierarchy_targets.json -o targets.glb
run bake-short bake fixtures/teapot.obj --motion fixtures/paper/fig5.json -o teapot_short.glb --rotations short
run verify verify teapot.glb --motion fixtures/paper/fig5.json --input fixtures/teapot.obj
run info info teapot.glb

quiet bake fixtures/teapot.obj --motion fixtures/paper/fig5.json --dense --fps 240 -o dense.glb --quiet
run reduce reduce dense.glb -o linear.glb
run reduce reduce dense.glb -o cubic.glb --interpolation cubic
run reduce verify cubic.glb --against dense.glb

quiet bake fixtures/teapot.obj --motion fixtures/paper/fig5.json --dense --fps 10 -o dense10.glb --quiet
run fit fit dense.glb --node teapot -o fit.json
run fit fit dense10.glb --node teapot -o fit10.json

printf '0 1.5\n' >"$work/times.txt"
run_json frames frames --motion fixtures/paper/fig5.json --at times.txt -o -
run_json trajectory trajectory --motion fixtures/paper/fig5.json --point 1 -2 0.5 -o -
run error bake fixtures/teapot.obj --motion tests/bad/zero_weight.json -o out.glb
cp fixtures/empties_spec.json "$blocks/empties-spec"
cp fixtures/paper/fig6.json "$blocks/fig6-spec"

splice README.md readme-bake text
splice docs/bake.md bake-targets text
splice docs/bake.md bake-short text
splice docs/bake.md verify text
splice docs/bake.md info text
splice docs/reduce.md reduce text
splice docs/reduce.md fit text
splice docs/frames.md frames text
splice docs/frames.md trajectory text
splice docs/guide.md error text
splice docs/spec.md empties-spec json
splice docs/spec.md fig6-spec json

# The README's examples, one command a line, each of which must succeed, in order (an `echo`
# line, which writes the batch manifest, is run by the shell).
examples=$(awk '/^## One example per command/ {on = 1} on && /^```sh/ {code = 1; next}
  code && /^```/ {exit} code' README.md | grep -E '^(ratmotion|echo) ')
while IFS= read -r line; do
  if [[ $line == echo* ]]; then
    (cd "$work" && bash -c "$line") || failed=1
    continue
  fi
  read -ra args <<<"${line#ratmotion }"
  if ! (cd "$work" && "$bin" "${args[@]}" >/dev/null 2>"$work/.err"); then
    echo "docs/make_examples.sh: the README's \`$line\` failed: $(cat "$work/.err")" >&2
    failed=1
  fi
done <<<"$examples"

if [ "$failed" -ne 0 ]; then
  if [ ${#check[@]} -gt 0 ]; then
    echo "docs/make_examples.sh: a page differs from what the binary prints; run bash docs/make_examples.sh" >&2
  fi
  exit 1
fi
