#!/usr/bin/env python3
"""Issue #12's benchmark: the key benchmark's cases baked by two binaries side by side in one
run, the one before the certified bound and the one after, alternating, in LINEAR and
CUBICSPLINE. Per case: keys per channel, the sampled maximum, the certified bound (for the
bake before, computed by the later binary's `verify` from its keys) and the median wall time of
the whole command (loading the teapot included), as ratios. Writes bench/CERTIFIED.md.

    python3 bench/certified.py BEFORE_BINARY AFTER_BINARY [--reps N]

bench/certified.sh builds BEFORE_BINARY from a given commit in a temporary worktree.
"""
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

root = Path(__file__).resolve().parent.parent
before, after = sys.argv[1], sys.argv[2]
reps = int(sys.argv[sys.argv.index("--reps") + 1]) if "--reps" in sys.argv else 7
teapot = root / "fixtures/teapot.obj"
cases = [(f, root / f"fixtures/paper/{f}.json") for f in
         ["fig1a", "fig1b", "fig2a", "fig2b", "fig3a", "fig3b", "fig4", "fig5", "fig6"]]
cases += [(f, root / f"bench/specs/{f}.json") for f in
          ["fast_slow_bezier", "burst_bspline", "uneven_interpolate"]]
work = Path(tempfile.mkdtemp())
# The narrow turns: all poses the identity but one turned 40 degrees, knots clustered
# around it (centre c, width d, duration 1 s).
for c, d in [(0.4637, 5e-4), (0.1, 1e-5), (0.9, 1e-4)]:
    poses = [{"translation": [0, 0, 0]} for _ in range(9)]
    poses[4] = {"translation": [0, 0, 0], "rotation": {"axis": [0, 0, 1], "angle_deg": 40}}
    spec = {"name": "turn", "kind": "bspline", "duration": 1.0, "degree": 3,
            "knots": [0, 0, 0, 0, c - d, c - d / 2, c, c + d / 2, c + d, 1, 1, 1, 1],
            "poses": poses}
    path = work / f"turn_{c}_{d}.json"
    path.write_text(json.dumps(spec))
    cases.append((f"turn c={c} d={d}", path))


def bake(binary, spec, interp, out):
    t = time.perf_counter()
    r = subprocess.run([binary, "bake", str(teapot), "--motion", str(spec), "-o", str(out),
                        "--interpolation", interp, "--json"], capture_output=True, text=True)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"{binary} bake {spec}: {r.stderr}")
    return json.loads(r.stdout), dt


def certified_of(out, spec):
    r = subprocess.run([after, "verify", str(out), "--motion", str(spec), "--input", str(teapot),
                        "--json"], capture_output=True, text=True)
    return json.loads(r.stdout)


rows = []
tot = {"before": 0.0, "after": 0.0}
for name, spec in cases:
    for interp in ["linear", "cubic"]:
        times = {"before": [], "after": []}
        reports = {}
        for _ in range(reps):
            for who, binary in [("before", before), ("after", after)]:
                out = work / f"{name}_{interp}_{who}.glb"
                rep, dt = bake(binary, spec, interp, out)
                times[who].append(dt)
                reports[who] = (rep, out)
        b, a = reports["before"][0], reports["after"][0]
        vb = certified_of(reports["before"][1], spec)
        va = certified_of(reports["after"][1], spec)
        med = {k: statistics.median(v) for k, v in times.items()}
        tot["before"] += med["before"]
        tot["after"] += med["after"]
        kb = max(c["keys"] for c in b["channels"])
        ka = max(c["keys"] for c in a["channels"])
        rows.append({
            "case": name, "interp": interp, "tolerance": a["tolerance"],
            "keys_before": kb, "keys_after": ka,
            "max_before": max(c["max_error"] for c in b["channels"]),
            "cert_before": vb["certified_error"],
            "max_after": a["max_error"], "cert_after": a["certified_error"],
            "verify_before": vb["outcome"], "verify_after": va["outcome"],
            "ms_before": med["before"] * 1e3, "ms_after": med["after"] * 1e3,
        })
        print(rows[-1], flush=True)

lines = [
    "# The certified bound, before and after (issue #12)",
    "",
    f"Side by side in one run, alternating, {reps} runs each, medians of the whole `bake` command "
    "(loading the teapot included). `before`: the binary before the certified bound (its keys "
    "checked at 64 samples per segment); its certified bound is computed by the later binary's "
    "`verify` from its keys. Tolerance 1e-4 of the teapot's diagonal.",
    "",
    "| case | interp | keys before | keys after | ratio | sampled before | certified before | "
    "verify before | sampled after | certified after | ms before | ms after | time ratio |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
]
for r in rows:
    lines.append(
        f"| {r['case']} | {r['interp']} | {r['keys_before']} | {r['keys_after']} | "
        f"{r['keys_after'] / r['keys_before']:.3f} | {r['max_before']:.3e} | {r['cert_before']:.3e} | "
        f"{r['verify_before']} | {r['max_after']:.3e} | {r['cert_after']:.3e} | "
        f"{r['ms_before']:.1f} | {r['ms_after']:.1f} | {r['ms_after'] / r['ms_before']:.2f} |")
key_rows = [r for r in rows if not r["case"].startswith("turn")]
worst = max(r["keys_after"] / r["keys_before"] for r in key_rows)
tb = sum(r["ms_before"] for r in key_rows)
ta = sum(r["ms_after"] for r in key_rows)
lines += [
    "",
    f"On the key benchmark's cases: keys at most {worst:.3f} times before on every case; time in "
    f"total {ta:.0f} ms after against {tb:.0f} ms before, {ta / tb:.2f} times. The `turn` rows "
    "are the issue's narrow turns (not in the key benchmark): before, a few keys and a file "
    "far beyond the tolerance.",
    "",
]
(root / "bench/CERTIFIED.md").write_text("\n".join(lines))
print("\n".join(lines))
