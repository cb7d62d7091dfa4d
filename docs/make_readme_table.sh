#!/usr/bin/env bash
# Writes the README's benchmark table (five rows) from the files the benchmarks write:
# bench/RESULTS.md (bash bench/run.sh) and bench/REDUCE.md (bench/reduce.py). No figure in the
# table is typed by hand. `--check` writes nothing and fails (with a diff) where the README's
# table is not what these files give; CI runs it.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
check=()
if [ "${1:-}" = "--check" ]; then
  check=(--check)
fi

python3 - <<'EOF' | python3 docs/splice.py "${check[@]}" README.md readme-table
import re
import sys

def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()

def find(pattern, text, path):
    m = re.search(pattern, text, re.M)
    if not m:
        sys.exit(f"docs/make_readme_table.sh: {path} has no line matching {pattern!r}")
    return m

results = read("bench/RESULTS.md")
reduce = read("bench/REDUCE.md")
p = "bench/RESULTS.md"
ours = find(r"^\| ratmotion: cubic_bezier \| [^|]+ \| ([^|]+) \| ([^|]+) \|$", results, p)
theirs = find(r"^\| nalgebra try_sclerp chain: cubic_bezier \| [^|]+ \| ([^|]+) \|", results, p)
keys = find(r"^Totals: adaptive LINEAR (\d+) and CUBIC (\d+) keys against (\d+) for the lowest "
            r"uniform rates: ([\d.]+) and ([\d.]+)", results, p)
obj = find(r"^\| ratmotion_obj \| ([\d.]+) \| (\d+) \|$", results, p)
assimp = find(r"^\| assimp_obj \| ([\d.]+) \| (\d+) \|$", results, p)
obj_ratio = find(r"^OBJ \(([^)]*)\) to GLB: ratmotion takes ([\d.]+) of assimp's wall time and "
                 r"([\d.]+) of its peak memory", results, p)
total = find(r"^\| in total \| \| ([\d.]+) \| [\d.]+ \| ([\d.]+) \| [\d.]+ \| ([\d.]+) \| [\d.]+ \| \|$",
             reduce, "bench/REDUCE.md")

section = results[results.index("## Keys per tolerance"):]
section = section[: section.index("\nTotals:")]
cases = len(re.findall(r"^\| [^|]+ \| [\d.e+-]+ \| \d+ \(", section, re.M))

rows = [
    ("poses per second, cubic Bézier, one core", ours[2].strip(), ours[1].strip(),
     f"{theirs[1].strip()}: nalgebra's `try_sclerp` chained", "RESULTS.md"),
    (f"`bake`: keys for {cases} motions on the teapot, LINEAR / CUBICSPLINE",
     f"{keys[4]} / {keys[5]}", f"{keys[1]} / {keys[2]}",
     f"{keys[3]}: the lowest uniform rate within the tolerance", "RESULTS.md"),
    ("`reduce`: keys, LINEAR / CUBICSPLINE, in total", f"{total[1]} / {total[2]}", "",
     "gltfpack `-af` at its lowest passing rate", "REDUCE.md"),
    ("`reduce --rotations short`: bytes of animation data, in total", total[3], "",
     "gltfpack `-af` at its lowest passing rate", "REDUCE.md"),
    (f"OBJ ({obj_ratio[1]}) to GLB: wall time, peak memory", f"{obj_ratio[2]}, {obj_ratio[3]}",
     f"{obj[1]} s, {obj[2]} MB", f"{assimp[1]} s, {assimp[2]} MB: `assimp export`", "RESULTS.md"),
]
print("| benchmark | ratio | ratmotion | compared with | from |")
print("|---|---|---|---|---|")
for what, ratio, value, peer, source in rows:
    print(f"| {what} | {ratio} | {value} | {peer} | [bench/{source}](bench/{source}) |")
EOF
