#!/usr/bin/env python3
"""How far the tolerance's split over a rig can take `reduce`'s LINEAR keys (issue #27).

    python3 bench/shares.py RATMOTION INPUT.glb [TOLERANCE]

(TOLERANCE: by default, what `reduce` takes for the input, 1e-4 of its scene's diagonal.)

`reduce` shares the tolerance T along chains (issue #24): each node re-keyed within a share,
the shares along every chain from the root adding up to at most T. This script measures,
for every node that some channel moves, the keys `reduce` gives that node alone (a copy of
the input in which only that node's channels are left) within shares of T from 1 down to
1/64, and then finds the split of T over the rig's tree with the fewest keys in all (a
dynamic programme over the tree, the shares on that grid, each node's keys taken as the
fewest at its share or any smaller one, and keeping its own keys at share 0). So no split
of the tolerance, placed as this build places keys, has fewer keys than the optimum printed:
a target below it needs fewer keys per node at the same share, not a better split.

Counted as `reduce` counts them: the node's keys over its channels that move (a channel whose
values all lie within 1e-5 of its first is still, and `reduce` removes it).

Prints a Markdown table (per node: its share at the optimum and its keys) and the totals.
"""
import json
import struct
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

SHARES = [1, 0.75, 0.5, 0.375, 0.25, 0.1875, 0.125, 0.09375, 0.0625, 0.03125, 0.015625]
GRID = 64  # the shares are multiples of T / GRID
STILL = 1e-5


def read(path):
    data = Path(path).read_bytes()
    if data[:4] != b"glTF":
        raise SystemExit(f"{path}: a GLB file is needed")
    n = struct.unpack("<I", data[12:16])[0]
    return json.loads(data[20:20 + n]), data[20 + n:]


def write(path, doc, rest):
    j = json.dumps(doc).encode()
    j += b" " * ((4 - len(j) % 4) % 4)
    total = 12 + 8 + len(j) + len(rest)
    Path(path).write_bytes(b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(j))
                           + b"JSON" + j + rest)


def floats(path, doc, rest, index):
    """The float values of accessor `index`, as tuples (the BIN chunk follows its header)."""
    a = doc["accessors"][index]
    if a["componentType"] != 5126 or "sparse" in a or "bufferView" not in a:
        raise SystemExit(f"{path}: accessor {index} is not a plain float accessor (quantized "
                         "or sparse keys): this script reads float keys only")
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[a["type"]]
    view = doc["bufferViews"][a["bufferView"]]
    stride = view.get("byteStride", 4 * width)
    base = 8 + view.get("byteOffset", 0) + a.get("byteOffset", 0)
    return [struct.unpack_from(f"<{width}f", rest, base + k * stride) for k in range(a["count"])]


def alone(doc, node):
    """A copy of `doc` whose animations move `node` alone."""
    doc = json.loads(json.dumps(doc))
    for a in doc["animations"]:
        keep = [c for c in a["channels"] if c["target"].get("node") == node]
        used = sorted({c["sampler"] for c in keep})
        renumber = {s: k for k, s in enumerate(used)}
        a["samplers"] = [a["samplers"][s] for s in used]
        for c in keep:
            c["sampler"] = renumber[c["sampler"]]
        a["channels"] = keep
    return doc


def reduced(ratmotion, path, tolerance, scratch):
    """`reduce --json`'s report of `path` (within `tolerance`, or its default)."""
    given = [] if tolerance is None else ["--tolerance", repr(tolerance)]
    out = subprocess.run([ratmotion, "reduce", str(path), "-o", str(scratch), "--json", *given],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"reduce {path}: {out.stderr}")
    return json.loads(out.stdout)


def keys_after(ratmotion, path, tolerance, scratch):
    return sum(a["keys_after"] for a in reduced(ratmotion, path, tolerance, scratch)["animations"])


def main():
    ratmotion, path = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as tmp:
        whole = reduced(ratmotion, path, float(sys.argv[3]) if len(sys.argv) > 3 else None,
                        Path(tmp) / "out.glb")
    tolerance = whole["tolerance"]
    doc, rest = read(path)
    if len(doc.get("animations", [])) != 1:
        raise SystemExit(f"{path}: one animation is measured; this file has "
                         f"{len(doc.get('animations', []))}")
    anim = doc["animations"][0]
    moving, kept = {}, {}
    for c in anim["channels"]:
        node = c["target"].get("node")
        s = anim["samplers"][c["sampler"]]
        values = floats(path, doc, rest, s["output"])
        if node is None or c["target"]["path"] == "weights":
            continue
        if any(max(abs(x - y) for x, y in zip(v, values[0])) > STILL for v in values):
            moving[node] = True
            kept[node] = kept.get(node, 0) + len(floats(path, doc, rest, s["input"]))
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    nodes = sorted(moving)
    keys = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in nodes:
            solo = Path(tmp) / f"node{n}.glb"
            write(solo, alone(doc, n), rest)
            keys[n] = {0: kept[n]}
            for s in SHARES:
                keys[n][round(GRID * s)] = keys_after(ratmotion, solo, s * tolerance,
                                                      Path(tmp) / "out.glb")

    def cost(n, units):
        return min(k for s, k in keys[n].items() if s <= units)

    def animated_parent(n):
        p = parent.get(n)
        while p is not None and p not in moving:
            p = parent.get(p)
        return p

    children = {n: [c for c in nodes if animated_parent(c) == n] for n in nodes}
    roots = [n for n in nodes if animated_parent(n) is None]
    grid = sorted(keys[nodes[0]])

    @lru_cache(None)
    def best(n, budget):
        return min((cost(n, s) + sum(best(c, budget - s)[0] for c in children[n]), s)
                   for s in grid if s <= budget)

    split = {}

    def walk(n, budget):
        _, s = best(n, budget)
        split[n] = s
        for c in children[n]:
            walk(c, budget - s)

    for r in roots:
        walk(r, GRID)
    name = lambda n: doc["nodes"][n].get("name", f"node {n}")  # noqa: E731
    print(f"{path}, T = {tolerance:g}: each node re-keyed alone within shares of T\n")
    print("| node | own keys | alone, whole T | share at the optimum | keys there |")
    print("|---|---|---|---|---|")
    for n in nodes:
        print(f"| {name(n)} | {kept[n]} | {cost(n, GRID)} | {split[n] / GRID:g} "
              f"| {cost(n, split[n])} |")
    total = sum(best(r, GRID)[0] for r in roots)
    print(f"\nkeys: own {sum(kept.values())}; each node alone within the whole T "
          f"{sum(cost(n, GRID) for n in nodes)}; the best split of T {total}; `reduce` of the "
          f"whole input {sum(a['keys_after'] for a in whole['animations'])}")


main()
