#!/usr/bin/env python3
"""Issue #13's benchmark: re-keying existing animations, ratmotion `reduce` against gltfpack
(`-af` at rates up to the lowest that meets the tolerance, and its default 30 Hz),
`gltf-transform resample` and `gltf-transform optimize`, side by side in one run. Inputs: ratmotion's dense 240 fps bakes of
the paper's figures (made by the key benchmark) and a long animation made here (60 s, 50
animated nodes, keys at 30 fps). Every output is measured by `ratmotion verify OUT --against IN`
(sampled maximum and certified bound) against the tolerance (1e-4 of the scene's diagonal),
and against the input's key floors (bench/floor.py: what no re-keying within the tolerance can
go below); an output certified within but below a floor on some channel fails the run.
Writes bench/REDUCE.md.

    python3 bench/reduce.py RATMOTION [--smoke]
"""
import json
import math
import os
import statistics
import struct
import subprocess
import sys
import time
from pathlib import Path

here = Path(__file__).resolve().parent
sys.path.insert(0, str(here))
import floor  # noqa: E402
bin_ = sys.argv[1]
smoke = "--smoke" in sys.argv
work = here / "work" / "reduce"
work.mkdir(parents=True, exist_ok=True)
npx = here / "node_modules" / ".bin"


def long_input(path, nodes=50, seconds=60.0, fps=30):
    """A scene of `nodes` boxes under one root, each with its own smooth translation and
    rotation keyed at `fps` (LINEAR) for `seconds`, at rest in its first frame's pose."""
    n = int(seconds * fps) + 1
    times = [i / fps for i in range(n)]
    bin_data = bytearray()
    views, accessors = [], []

    def push(values, kind, minmax=False):
        off = len(bin_data)
        bin_data.extend(struct.pack(f"<{len(values)}f", *values))
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(values) * 4})
        width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[kind]
        a = {"bufferView": len(views) - 1, "componentType": 5126, "count": len(values) // width,
             "type": kind}
        if minmax:
            a["min"] = [min(values[k::width]) for k in range(width)]
            a["max"] = [max(values[k::width]) for k in range(width)]
        accessors.append(a)
        return len(accessors) - 1

    box = [-0.5, -0.5, -0.5, 0.5, -0.5, -0.5, 0.5, 0.5, 0.5]
    pos = push(box, "VEC3", True)
    t_acc = push(times, "SCALAR", True)
    samplers, channels, node_list = [], [], [{"name": "root", "children": list(range(1, nodes + 1))}]
    for k in range(nodes):
        f = 0.05 + 0.01 * k
        tr, rot = [], []
        for t in times:
            tr += [3 * math.cos(2 * math.pi * f * t) + k % 10, 2 * math.sin(2 * math.pi * 1.3 * f * t),
                   k // 10 + 0.5 * math.sin(2 * math.pi * 0.7 * f * t)]
            ang = 2 * math.pi * f * t * (1 + 0.3 * math.sin(0.5 * t))
            ax = (math.sin(0.1 * k), math.cos(0.1 * k), 0.5)
            ln = math.sqrt(sum(c * c for c in ax))
            s = math.sin(ang / 2) / ln
            rot += [ax[0] * s, ax[1] * s, ax[2] * s, math.cos(ang / 2)]
        # Continuous signs, as exporters write them.
        for i in range(4, len(rot), 4):
            if sum(rot[i + j] * rot[i - 4 + j] for j in range(4)) < 0:
                for j in range(4):
                    rot[i + j] = -rot[i + j]
        a_t, a_r = push(tr, "VEC3"), push(rot, "VEC4")
        samplers += [{"input": t_acc, "output": a_t}, {"input": t_acc, "output": a_r}]
        channels += [{"sampler": 2 * k, "target": {"node": k + 1, "path": "translation"}},
                     {"sampler": 2 * k + 1, "target": {"node": k + 1, "path": "rotation"}}]
        # At rest, the pose of the first frame (as exporters write the scene at its current
        # frame), so the scene's diagonal, and the default tolerance, are those of the scene.
        node_list.append({"name": f"part{k}", "mesh": 0, "translation": tr[0:3],
                          "rotation": rot[0:4]})
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": node_list,
           "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
           "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(bin_data)}],
           "animations": [{"name": "long", "samplers": samplers, "channels": channels}]}
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    bin_data += b"\0" * (-len(bin_data) % 4)
    total = 12 + 8 + len(text) + 8 + len(bin_data)
    path.write_bytes(b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(text)) + b"JSON"
                     + text + struct.pack("<I", len(bin_data)) + b"BIN\0" + bytes(bin_data))


def timed(cmd, runs=1):
    """The command's result and its median wall time over `runs` runs (these machines are
    noisy: one run of a second can be a third off)."""
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True)
        times.append(time.perf_counter() - t)
        if r.returncode != 0:
            break
    return r, statistics.median(times)


def animation_stats(path):
    """Keys over all channels and bytes of sampler data, from `ratmotion info --json` and the
    file's accessors."""
    data = path.read_bytes()
    n = struct.unpack("<I", data[12:16])[0]
    j = json.loads(data[20:20 + n])
    acc = j.get("accessors", [])
    size = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
    comp = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
    keys = bytes_ = 0
    for a in j.get("animations", []):
        seen = set()
        for s in a["samplers"]:
            for k in ("input", "output"):
                if s[k] not in seen:
                    seen.add(s[k])
                    x = acc[s[k]]
                    bytes_ += x["count"] * size.get(x["type"], 16) * comp[x["componentType"]]
        for c in a["channels"]:
            keys += acc[a["samplers"][c["sampler"]]["input"]]["count"]
    return keys, bytes_


def channel_keys(path):
    """(animation, node, path) -> (interpolation, keys) of every channel of the file."""
    j = floor.load(path)[0]
    out = {}
    for i, a in enumerate(j.get("animations", [])):
        for c in a["channels"]:
            s = a["samplers"][c["sampler"]]
            t = c.get("target", {})
            if "node" in t:
                out[(a.get("name", f"animations[{i}]"), t["node"], t.get("path"))] = (
                    s.get("interpolation", "LINEAR"), j["accessors"][s["input"]]["count"])
    return out


def below_floor(out, floors):
    """The channels of `out` with fewer keys than their floor (LINEAR, or CUBICSPLINE for
    translations), as (channel, keys, floor)."""
    bad = []
    for ch, (interp, keys) in channel_keys(out).items():
        f = floors.get(ch, {}).get({"LINEAR": "linear", "CUBICSPLINE": "cubic"}.get(interp, ""), 0)
        if keys < f:
            bad.append((ch, keys, f))
    return bad


def floor_total(floors, kind):
    return sum(v.get(kind, 0) for v in floors.values())


def bytes_floor(floors):
    """Bytes of animation data that no LINEAR re-keying within the tolerance with 16-bit
    rotations (as `--rotations short` stores them; translations are floats, as glTF requires)
    can do without, from the channels' LINEAR floors: 12 bytes per translation key, 8 per
    rotation key, and per animation a times accessor at least as long as its longest channel
    (channels may share one), where no two channels share an output accessor."""
    by_animation = {}
    for (a, _node, path), v in floors.items():
        n = v.get("linear", 0)
        per = {"translation": 12, "rotation": 8}.get(path, 0)
        total, longest = by_animation.get(a, (0, 0))
        by_animation[a] = (total + per * n, max(longest, n))
    return sum(total + 4 * longest for total, longest in by_animation.values())


def all_linear(out, floors):
    """Whether every channel of `out` given a floor is LINEAR and no two channels of an
    animation read one output accessor (the bytes floor's premises)."""
    j = floor.load(out)[0]
    for a in j.get("animations", []):
        outputs = [a["samplers"][c["sampler"]]["output"] for c in a["channels"]]
        if len(outputs) != len(set(outputs)):
            return False
    return all(interp == "LINEAR" for ch, (interp, _) in channel_keys(out).items() if ch in floors)


def against(out, inp):
    r = subprocess.run([bin_, "verify", str(out), "--against", str(inp), "--json"],
                       capture_output=True, text=True)
    try:
        v = json.loads(r.stdout)
        return v["max_error"], v["certified_error"], v["tolerance"], v["outcome"]
    except Exception:
        # The message without its prefix and file name, up to the first `;`.
        why = r.stderr.strip().removeprefix("ratmotion: error: ").removeprefix(f"{out}: ").split(";")[0]
        return math.inf, math.inf, math.nan, f"verify exit {r.returncode}: {why}"


# The floors first, on inputs whose floors are known by construction.
floor.self_test(str(work))

inputs = []
figs = ["fig1a", "fig5"] if smoke else ["fig1a", "fig1b", "fig2a", "fig2b", "fig3a", "fig3b", "fig4", "fig5", "fig6"]
for f in figs:
    p = here / "work" / f"{f}_dense240.glb"
    if p.exists():
        inputs.append((f"{f} (240 fps)", p))
# Blender's sampled exports of an armature animation, at 24 and 60 fps (full runs only).
import shutil
if not smoke and shutil.which("blender"):
    for fps in (24, 60):
        p = work / f"blender_{fps}.glb"
        # Blender's Python must not see this interpreter's environment: it finds its home
        # from the first python3 on PATH, and its glTF exporter needs that home's numpy.
        env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
        env["PATH"] = os.pathsep.join(d for d in env.get("PATH", "").split(os.pathsep)
                                      if "pyenv" not in d and "virtualenv" not in d)
        r = subprocess.run(["blender", "--background", "--factory-startup", "--python",
                            str(here / "blender_anim.py"), "--", str(p), str(fps)],
                           capture_output=True, text=True, env=env)
        if r.returncode == 0 and p.exists():
            inputs.append((f"Blender armature, sampled at {fps} fps", p))
# The deep rig (issue #24): Blender's 34-joint walk sampled at every frame, as committed in
# fixtures/rigs (tests/realworld/make_rigs.sh makes it).
rigs = here.parent / "fixtures" / "rigs"
for f, label in [("walk24", "Blender deep rig (34 joints), 24 fps"), ("walk60", "Blender deep rig (34 joints), 60 fps")]:
    if (rigs / f"{f}.glb").exists() and (not smoke or f == "walk24"):
        inputs.append((label, rigs / f"{f}.glb"))
long_path = work / "long.glb"
if smoke:
    long_input(long_path, nodes=5, seconds=6.0)
else:
    long_input(long_path)
inputs.append(("long (60 s, 50 nodes)" if not smoke else "long (smoke: 6 s, 5 nodes)", long_path))

rates = [15, 30, 60] if smoke else [10, 15, 24, 30, 60, 120, 240]
sizes = {name: p.stat().st_size for name, p in inputs}


def inp_size(name):
    return sizes[name]

rows = []
timings = []  # per input: (tool, reduce time, verify --against time) of ratmotion's outputs
faults = []
for name, inp in inputs:
    k0, b0 = animation_stats(inp)
    # Times on the long input (the one with a target) are medians of three runs.
    runs = 3 if inp == long_path else 1
    results = []
    verify_times = {}  # each output's `verify --against` wall time
    state = {}  # the input's floors, once a verify has given the tolerance

    def record(tool, out, dt, ok_run):
        if not ok_run:
            results.append((tool, None, None, math.inf, math.inf, math.nan, "failed", dt, None))
            return
        k, b = animation_stats(out)
        t = time.perf_counter()
        e, c, tol, outcome = against(out, inp)
        verify_times[tool] = time.perf_counter() - t
        results.append((tool, k, b, e, c, tol, outcome, dt, out.stat().st_size))
        if "floors" not in state and math.isfinite(tol):
            state["floors"] = floor.floors(inp, tol)
        floors = state.get("floors")
        # What is certified within has at least the keys no re-keying can do without: a channel
        # below its floor is a fault of the bound or of the floor.
        if outcome == "within" and floors is not None:
            for ch, keys, f in below_floor(out, floors):
                faults.append(f"{name}: {tool}: {ch} has {keys} keys, below its floor {f}")
            # The same of the bytes, for an output of 16-bit or float rotations, all LINEAR.
            if tool.startswith("ratmotion reduce linear") and all_linear(out, floors) and b < bytes_floor(floors):
                faults.append(f"{name}: {tool}: {b} bytes, below the bytes floor {bytes_floor(floors)}")

    for interp, extra in [("linear", []), ("linear", ["--rotations", "short"]), ("cubic", [])]:
        tag = interp + ("_short" if extra else "")
        out = work / f"{inp.stem}_reduce_{tag}.glb"
        r, dt = timed([bin_, "reduce", str(inp), "-o", str(out), "--interpolation", interp, "--quiet", *extra],
                      runs)
        record(f"ratmotion reduce {interp}{' --rotations short' if extra else ''}", out, dt, r.returncode == 0)
    def gltfpack_at(hz, label=None, runs=runs):
        out = work / f"{inp.stem}_gltfpack_{hz}.glb"
        r, dt = timed([str(npx / "gltfpack"), "-i", str(inp), "-o", str(out), "-noq", "-kn", "-km", "-af", str(hz)],
                      runs)
        record(label or f"gltfpack -af {hz}", out, dt, r.returncode == 0)
        # Passing: the sampled maximum within the tolerance (gltfpack's own 16-bit keys are off
        # unit norm, so its certified bound may be a little above: `unproven` passes too).
        return results[-1][6] == "within" or results[-1][3] <= results[-1][5]

    passing = None
    failed = 0
    for hz in rates:
        if gltfpack_at(hz):
            passing = hz
            break
        failed = hz
    # The grid's passing rate may be well above the lowest one: every integer rate between the
    # last failing one and it is tried upward, and the first that passes is gltfpack's lowest.
    lowest = None
    if passing is not None:
        lowest = len(results) - 1
        # One run each (the rates that fail are not shown); the one that passes is timed as
        # the others are.
        for hz in range(failed + 1, passing):
            if gltfpack_at(hz, runs=1):
                if runs > 1:
                    results.pop()
                    gltfpack_at(hz)
                passing = hz
                lowest = len(results) - 1
                break
            results.pop()
        results[lowest] = (results[lowest][0] + " (lowest passing integer rate)", *results[lowest][1:])
    out = work / f"{inp.stem}_gltfpack_default.glb"
    r, dt = timed([str(npx / "gltfpack"), "-i", str(inp), "-o", str(out), "-noq", "-kn", "-km"], runs)
    record("gltfpack (default 30 Hz)", out, dt, r.returncode == 0)
    # -af 0: no resampling (the keys as they are, 16-bit rotations, one times accessor shared by
    # the channels with the same times, constant channels dropped): issue #24's reference.
    out = work / f"{inp.stem}_gltfpack_af0.glb"
    r, dt = timed([str(npx / "gltfpack"), "-i", str(inp), "-o", str(out), "-noq", "-kn", "-km", "-af", "0"],
                  runs)
    record("gltfpack -af 0", out, dt, r.returncode == 0)
    out = work / f"{inp.stem}_resample.glb"
    r, dt = timed([str(npx / "gltf-transform"), "resample", str(inp), str(out)], runs)
    record("gltf-transform resample", out, dt, r.returncode == 0)
    # optimize, with what would change the scene graph or the geometry off: its animation
    # steps, and its meshopt compression (which quantizes the meshes into new node transforms;
    # verify --against decodes it and compares each file's own boxes).
    out = work / f"{inp.stem}_optimize.glb"
    r, dt = timed([str(npx / "gltf-transform"), "optimize", str(inp), str(out), "--flatten", "false",
                   "--join", "false", "--instance", "false", "--simplify", "false", "--palette", "false",
                   "--texture-compress", "false", "--prune", "false", "--weld", "false"], runs)
    record("gltf-transform optimize", out, dt, r.returncode == 0)
    rows.append((name, k0, b0, results, passing, lowest, state.get("floors", {})))
    timings.append((name, [(x[0], x[7], verify_times.get(x[0])) for x in results if x[0].startswith("ratmotion")]))
    print(name, k0, b0, passing, flush=True)
    for x in results:
        print("   ", x, flush=True)

lines = ["# Re-keying existing animations (issues #13 and #24)", "",
         "Side by side in one run. Errors by `ratmotion verify OUT --against IN`: the sampled maximum "
         "and the certified bound, in scene units, against the tolerance (1e-4 of the scene's diagonal). "
         "gltfpack runs with `-noq -kn -km` (no quantization, nodes and materials kept) so that only the "
         "animation changes; `-af` rates of the grid " + ", ".join(map(str, rates)) + " are tried upward "
         "until one meets the tolerance (its sampled maximum within it), then every integer rate between "
         "the last failing one and it, upward: the first that passes is gltfpack's lowest passing rate "
         "(the grid's failing rates are shown, the integer rates that fail are not). Times on the long "
         "input are the median of three runs of each tool.", ""]
for name, k0, b0, results, passing, lowest, floors in rows:
    lines += [f"## {name}: {k0} keys, {b0} bytes of animation data", "",
              "| tool | keys | bytes | file bytes | sampled error | certified | tolerance | verify | time (s) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for tool, k, b, e, c, tol, outcome, dt, size in results:
        lines.append(f"| {tool} | {k} | {b} | {size} | {e:.3e} | {c:.3e} | {tol:.3e} | {outcome} | {dt:.2f} |")
    lines.append("")
    lines.append(f"Lowest passing gltfpack rate: {passing if passing else 'none tried'}.")
    lines.append("")
    if floors:
        lin_f, cub_f = floor_total(floors, "linear"), floor_total(floors, "cubic")
        lines.append(f"Floors (`bench/floor.py`, over the {len(floors)} channels given one): no re-keying "
                     f"within the tolerance has fewer than {lin_f} LINEAR keys or {cub_f} CUBICSPLINE "
                     f"translation keys there, nor, LINEAR with 16-bit rotations, fewer than "
                     f"{bytes_floor(floors)} bytes of animation data.")
    else:
        lines.append("Floors: no channel is given one (skinned meshes or moving ancestors).")
    lines.append("")

# The targets as ratios to gltfpack's lowest passing rate: LINEAR keys (at most 0.5 in
# total), CUBICSPLINE keys (at most 0.1), bytes with 16-bit rotations (at most 0.5), and on the
# long input the wall time (at most 5x); beside them, the floors' ratios: what no re-keying
# within the tolerance can go below.
lines += ["## Against gltfpack's lowest passing rate", "",
          "Ratios of ratmotion's figure to gltfpack's at its lowest passing integer `-af` rate, per input "
          "with such a rate and in total over them (targets: LINEAR keys 0.5, CUBICSPLINE keys 0.1, "
          "bytes with `--rotations short` 0.5, wall time on the long input 5). The floors' columns: the "
          "keys that no re-keying within the tolerance can do without (`bench/floor.py`; channels it "
          "gives no floor count 0, CUBICSPLINE rotations among them), as a ratio to the same keys of "
          "gltfpack's; and the bytes that no LINEAR re-keying with 16-bit rotations can do without "
          "(12 per translation key, 8 per rotation key of those floors, and per animation 4 per key "
          "of its longest channel, for one times accessor they might all share; no output accessor "
          "shared), as a ratio to gltfpack's bytes.", "",
          "| input | gltfpack rate | LINEAR keys | floor | CUBICSPLINE keys | floor | `--rotations short` bytes | floor | time, LINEAR |",
          "|---|---|---|---|---|---|---|---|---|"]
sums = [0, 0, 0, 0, 0, 0, 0, 0]  # LINEAR, CUBICSPLINE keys, 16-bit bytes; gltfpack's keys, bytes; floors
for name, k0, b0, results, passing, lowest, floors in rows:
    if lowest is None:
        lines.append(f"| {name} | none passes | | | | | | | |")
        continue
    by = {x[0]: x for x in results}
    lin, short, cub = (by["ratmotion reduce linear"], by["ratmotion reduce linear --rotations short"],
                       by["ratmotion reduce cubic"])
    g = results[lowest]
    if None in (lin[1], short[2], cub[1], g[1]):
        lines.append(f"| {name} | {passing} | a run failed | | | | | | |")
        continue
    lin_f, cub_f, bytes_f = floor_total(floors, "linear"), floor_total(floors, "cubic"), bytes_floor(floors)
    sums = [a + b for a, b in zip(sums, [lin[1], cub[1], short[2], g[1], g[2], lin_f, cub_f, bytes_f])]
    lines.append(f"| {name} | {passing} | {lin[1] / g[1]:.2f} | {lin_f / g[1]:.2f} | {cub[1] / g[1]:.3f} | "
                 f"{cub_f / g[1]:.3f} | {short[2] / g[2]:.2f} | {bytes_f / g[2]:.2f} | {lin[7] / max(g[7], 1e-9):.1f}x |")
if sums[3]:
    lines.append(f"| in total | | {sums[0] / sums[3]:.2f} | {sums[5] / sums[3]:.2f} | {sums[1] / sums[3]:.3f} | "
                 f"{sums[6] / sums[3]:.3f} | {sums[2] / sums[4]:.2f} | {sums[7] / sums[4]:.2f} | |")
lines.append("")

# Issue #24: per input, keys, animation bytes and file bytes against gltfpack -af 0 (which
# re-keys nothing) and gltf-transform resample, with the floors; with --rotations short the
# animation bytes at most gltfpack -af 0's on the Blender rigs and the long input.
lines += ["## Against gltfpack -af 0 and gltf-transform resample", "",
          "Per input: keys, bytes of animation data and the file's bytes as written, for ratmotion's "
          "three outputs and for `gltfpack -af 0 -noq -kn -km` (the keys as they are, 16-bit "
          "rotations, one times accessor per set of times) and `gltf-transform resample`; each ratio "
          "is to gltfpack -af 0's figure. `verify` says whether `verify --against` certifies the "
          "output within the tolerance. The floors are `bench/floor.py`'s (keys, and bytes with "
          "16-bit rotations); a rig of skinned joints below moving joints has none.", "",
          "| input | tool | keys | animation bytes | file bytes | verify |",
          "|---|---|---|---|---|---|"]
short_met = []
for name, k0, b0, results, passing, lowest, floors in rows:
    by = {x[0]: x for x in results}
    ref = by.get("gltfpack -af 0")
    if ref is None or ref[1] is None:
        lines.append(f"| {name} | gltfpack -af 0 failed | | | | |")
        continue
    lines.append(f"| {name} | input | {k0} | {b0} | {inp_size(name)} | |")
    for tool in ["ratmotion reduce linear", "ratmotion reduce linear --rotations short",
                 "ratmotion reduce cubic", "gltfpack -af 0", "gltf-transform resample"]:
        x = by.get(tool)
        if x is None or x[1] is None:
            lines.append(f"| | {tool} | failed | | | |")
            continue
        lines.append(f"| | {tool} | {x[1]} ({x[1] / ref[1]:.2f}) | {x[2]} ({x[2] / ref[2]:.2f}) | "
                     f"{x[8]} ({x[8] / ref[8]:.2f}) | {x[6]} |")
    if floors:
        lines.append(f"| | floors | {floor_total(floors, 'linear')} | {bytes_floor(floors)} | | |")
    short = by.get("ratmotion reduce linear --rotations short")
    if short is not None and short[2] is not None and (name.startswith("Blender") or name.startswith("long")):
        short_met.append((name, short[2], ref[2]))
lines.append("")
if short_met:
    lines += ["With `--rotations short`, animation bytes against gltfpack -af 0's (target: at most 1.00 "
              "on the Blender rigs and the long input):", ""]
    lines += [f"- {n}: {a} against {g} bytes, {a / g:.3f}: {'met' if a <= g else 'NOT met'}" for n, a, g in short_met]
    lines.append("")
lines += ["## `verify --against` against `reduce`", "",
          "Wall times in seconds of each ratmotion output's `reduce` (the median of three runs on the "
          "long input) and of one `verify --against` of it, which runs the same certification "
          "(target: verify at most reduce's time).", "",
          "| input | output | reduce (s) | verify --against (s) | ratio |", "|---|---|---|---|---|"]
for name, ts in timings:
    for tool, dt, vt in ts:
        if vt is not None:
            lines.append(f"| {name} | {tool.removeprefix('ratmotion reduce ')} | {dt:.2f} | {vt:.2f} | {vt / max(dt, 1e-9):.2f} |")
lines.append("")
lines += ["## Floors checked", "",
          "Every output that `verify --against` certifies within has, on each channel given a floor, at "
          "least the floor's keys, and each of ratmotion's LINEAR outputs at least the bytes floor (a "
          "channel or an output below it would be a fault of the certified bound or of the floor): "
          + ("so it is here." if not faults else "NOT SO:"), ""]
lines += [f"- {f}" for f in faults]
if faults:
    lines.append("")
(work.parent / "REDUCE.smoke.md" if smoke else here / "REDUCE.md").write_text("\n".join(lines))
print("\n".join(lines))
if faults:
    sys.exit("bench/reduce.py: outputs certified within have fewer keys than their floors")
