#!/usr/bin/env python3
"""How far a split of the tolerance along chains takes a rig's LINEAR keys (issue #27).

    python3 bench/shares.py RATMOTION INPUT.glb [TOLERANCE]

(TOLERANCE: by default, what `reduce` takes for the input, 1e-4 of its scene's diagonal.)

`reduce` shares the tolerance T along chains (issue #24): each node is re-keyed within a share,
and along every chain from the root the bounds the nodes reach add up to at most T. This script
measures, for every node that some channel moves, the keys `reduce` gives that node and the
bound it reaches, within 11 shares of T from 1 down to 1/64. Each node is measured in a copy of
the input whose animation moves that node alone: its descendants that move in the input hold
their first keys, by channels of one key each, so that `reduce` measures the node over the
region they sweep as it does in the whole rig. Then a dynamic programme over the node tree
finds the split with the fewest keys in all: each node takes one of its measured shares (its
bound charged to every chain through it, rounded up to T/64) or keeps its own keys (charged
nothing), with every chain within T.

This is an optimum over those measured choices, not a floor: a share between two measured
ones can save a key here and there (`reduce`'s keys are not even monotone in the share), and
the keys are this build's placement, of each node alone.

A channel counts as moving where some value lies farther than 1e-5 from its first (`reduce`
itself calls a channel still within 1% of the node's tolerance in scene units; on the rigs
here the still channels move by 1e-7 at most). Keys are counted over a node's translation,
rotation and scale channels in the file `reduce` writes.

Prints a Markdown table (per node: its own keys, its keys alone within the whole T, and its
share, bound and keys at the optimum) and the totals.
"""
import json
import math
import struct
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

SHARES = [1, 0.75, 0.5, 0.375, 0.25, 0.1875, 0.125, 0.09375, 0.0625, 0.03125, 0.015625]
GRID = 64  # chains are charged in multiples of T / GRID
STILL = 1e-5
PATHS = ("translation", "rotation", "scale")


def read(path):
    data = Path(path).read_bytes()
    if data[:4] != b"glTF" or len(data) < 28:
        raise SystemExit(f"{path}: a GLB file is needed")
    n, kind = struct.unpack("<II", data[12:20])
    if kind != 0x4E4F534A:
        raise SystemExit(f"{path}: the first chunk is not JSON")
    doc = json.loads(data[20:20 + n])
    rest = data[20 + n:]
    if len(rest) < 8 or struct.unpack("<I", rest[4:8])[0] != 0x004E4942:
        raise SystemExit(f"{path}: no BIN chunk follows the JSON")
    if any("uri" in b for b in doc.get("buffers", [])[:1]):
        raise SystemExit(f"{path}: buffer 0 is not the BIN chunk")
    return doc, bytearray(rest[8:8 + struct.unpack("<I", rest[:4])[0]])


def write(path, doc, binary):
    doc["buffers"][0]["byteLength"] = len(binary)
    j = json.dumps(doc).encode()
    j += b" " * ((4 - len(j) % 4) % 4)
    b = bytes(binary) + b"\0" * ((4 - len(binary) % 4) % 4)
    total = 12 + 8 + len(j) + 8 + len(b)
    Path(path).write_bytes(b"glTF" + struct.pack("<II", 2, total)
                           + struct.pack("<I", len(j)) + b"JSON" + j
                           + struct.pack("<I", len(b)) + b"BIN\0" + b)


def floats(path, doc, binary, index):
    """The float values of accessor `index`, as tuples."""
    a = doc["accessors"][index]
    if a["componentType"] != 5126 or "sparse" in a or "bufferView" not in a:
        raise SystemExit(f"{path}: accessor {index} is not a plain float accessor (quantized "
                         "or sparse keys): this script reads float keys only")
    view = doc["bufferViews"][a["bufferView"]]
    if view.get("buffer", 0) != 0:
        raise SystemExit(f"{path}: accessor {index} is not in the BIN chunk")
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[a["type"]]
    stride = view.get("byteStride", 4 * width)
    base = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    return [struct.unpack_from(f"<{width}f", binary, base + k * stride) for k in range(a["count"])]


def append(doc, binary, values, kind):
    """A new float accessor of `values` (tuples of one `kind`), at the end of the binary."""
    while len(binary) % 4:
        binary.append(0)
    offset = len(binary)
    for v in values:
        binary.extend(struct.pack(f"<{len(v)}f", *v))
    doc["bufferViews"].append({"buffer": 0, "byteOffset": offset,
                               "byteLength": len(binary) - offset})
    acc = {"bufferView": len(doc["bufferViews"]) - 1, "componentType": 5126,
           "count": len(values), "type": kind}
    if kind == "SCALAR":
        acc["min"], acc["max"] = [min(v[0] for v in values)], [max(v[0] for v in values)]
    doc["accessors"].append(acc)
    return len(doc["accessors"]) - 1


def alone(path, doc, binary, node, held):
    """A copy of the document (and its binary) whose animation moves `node` alone; each
    channel of `held` (nodes below it that move in the input) holds its first key, as the
    node's rest too, by a channel of one key (so the node is measured over what they sweep)."""
    doc = json.loads(json.dumps(doc))
    binary = bytearray(binary)
    a = doc["animations"][0]
    keep = [c for c in a["channels"] if c["target"].get("node") == node]
    used = sorted({c["sampler"] for c in keep})
    renumber = {s: k for k, s in enumerate(used)}
    samplers = [a["samplers"][s] for s in used]
    for c in keep:
        c["sampler"] = renumber[c["sampler"]]
    for c in a["channels"]:
        target = c["target"]
        if target.get("node") not in held or target["path"] not in PATHS:
            continue
        s = a["samplers"][c["sampler"]]
        first = floats(path, doc, binary, s["output"])
        first = first[1] if s.get("interpolation") == "CUBICSPLINE" else first[0]
        t0 = floats(path, doc, binary, s["input"])[0]
        kind = "VEC4" if target["path"] == "rotation" else "VEC3"
        samplers.append({"input": append(doc, binary, [t0], "SCALAR"),
                         "output": append(doc, binary, [first], kind),
                         "interpolation": "LINEAR"})
        keep.append({"sampler": len(samplers) - 1, "target": dict(target)})
        n = doc["nodes"][target["node"]]
        n.pop("matrix", None)
        n[target["path"]] = list(first)
    a["samplers"], a["channels"] = samplers, keep
    return doc, binary


def reduced(ratmotion, path, tolerance, scratch):
    """`reduce --json`'s report of `path` (within `tolerance`, or its default)."""
    given = [] if tolerance is None else ["--tolerance", repr(tolerance)]
    out = subprocess.run([ratmotion, "reduce", str(path), "-o", str(scratch), "--json", *given],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"reduce {path}: {out.stderr}")
    return json.loads(out.stdout)


def keys_of(path, node):
    """The keys of `node`'s translation, rotation and scale channels in the GLB at `path`."""
    doc, _ = read(path)
    a = doc["animations"][0] if doc.get("animations") else {"channels": []}
    return sum(doc["accessors"][a["samplers"][c["sampler"]]["input"]]["count"]
               for c in a["channels"]
               if c["target"].get("node") == node and c["target"]["path"] in PATHS)


def main():
    ratmotion, path = sys.argv[1], sys.argv[2]
    doc, binary = read(path)
    if len(doc.get("animations", [])) != 1:
        raise SystemExit(f"{path}: one animation is measured; this file has "
                         f"{len(doc.get('animations', []))}")
    anim = doc["animations"][0]
    moving, kept = {}, {}
    for c in anim["channels"]:
        node = c["target"].get("node")
        if node is None or c["target"]["path"] not in PATHS:
            continue
        s = anim["samplers"][c["sampler"]]
        values = floats(path, doc, binary, s["output"])
        if s.get("interpolation") == "CUBICSPLINE":
            values = values[1::3]
        if any(max(abs(x - y) for x, y in zip(v, values[0])) > STILL for v in values):
            moving[node] = True
            kept[node] = kept.get(node, 0) + len(floats(path, doc, binary, s["input"]))
    if not moving:
        raise SystemExit(f"{path}: no channel moves a node")
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}

    def animated_parent(n):
        p = parent.get(n)
        while p is not None and p not in moving:
            p = parent.get(p)
        return p

    def below(n):
        return {m for m in moving if m != n and n in ancestors(m)}

    def ancestors(m):
        out, p = set(), parent.get(m)
        while p is not None:
            out.add(p)
            p = parent.get(p)
        return out

    nodes = sorted(moving)
    # Per node: (chain units charged, keys) for each way measured; share 0 keeps its keys.
    options = {}
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp) / "out.glb"
        whole = reduced(ratmotion, path, float(sys.argv[3]) if len(sys.argv) > 3 else None,
                        scratch)
        tolerance = whole["tolerance"]
        for n in nodes:
            solo = Path(tmp) / f"node{n}.glb"
            write(solo, *alone(path, doc, binary, n, below(n)))
            options[n] = {0.0: (0, kept[n], 0.0)}
            for s in SHARES:
                r = reduced(ratmotion, solo, s * tolerance, scratch)["animations"][0]
                # A node whose keys are all kept is in no entry of `nodes`: bound 0.
                own = [x for x in r["nodes"] if x["node"] == n]
                bound = own[0]["certified_error"] if own else 0.0
                keys = keys_of(scratch, n)
                units = math.ceil(bound / tolerance * GRID - 1e-9)
                options[n][s] = (max(units, 0), keys, bound)

    children = {n: [c for c in nodes if animated_parent(c) == n] for n in nodes}
    roots = [n for n in nodes if animated_parent(n) is None]

    @lru_cache(None)
    def best(n, budget):
        return min((k + sum(best(c, budget - u)[0] for c in children[n]), s)
                   for s, (u, k, _) in options[n].items() if u <= budget)

    split = {}

    def walk(n, budget):
        _, s = best(n, budget)
        split[n] = s
        for c in children[n]:
            walk(c, budget - options[n][s][0])

    for r in roots:
        walk(r, GRID)

    def name(n):
        return doc["nodes"][n].get("name", f"node {n}")

    print(f"{path}, T = {tolerance:g}: each node re-keyed alone within shares of T\n")
    print("| node | own keys | alone, the whole T | share at the optimum | its bound / T | keys there |")
    print("|---|---|---|---|---|---|")

    def rows(n, depth):
        u, k, b = options[n][split[n]]
        print(f"| {'. ' * depth}{name(n)} | {kept[n]} | {options[n][1][1]} | {split[n]:g} "
              f"| {b / tolerance:.3f} | {k} |")
        for c in children[n]:
            rows(c, depth + 1)

    for r in roots:
        rows(r, 0)
    total = sum(best(r, GRID)[0] for r in roots)
    print(f"\nkeys: own {sum(kept.values())}; each node alone within the whole T "
          f"{sum(options[n][1][1] for n in nodes)}; the best split of those measured {total}; "
          f"`reduce` of the whole input {sum(a['keys_after'] for a in whole['animations'])}")


main()
