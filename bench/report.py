"""Writes bench/RESULTS.md from the measurements of bench/run.sh."""
import json
import os
import re
import subprocess
import sys

work, root = sys.argv[1], sys.argv[2]
BATCH = 100_000


def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True).stdout.strip()
    except OSError:
        return "?"


def lock_version(name):
    text = open(os.path.join(root, "Cargo.lock")).read()
    m = re.search(r'name = "%s"\nversion = "([^"]+)"' % re.escape(name), text)
    return m.group(1) if m else "?"


def npm_version(pkg):
    try:
        return json.load(open(os.path.join(root, "bench/node_modules", pkg, "package.json")))["version"]
    except OSError:
        return "?"


cpu = sh("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2").strip()
cores = sh("nproc")
mem = sh("free -g | awk '/Mem:/ {print $2}'")
rustc = sh("rustc --version")
assimp = sh("dpkg-query -W -f='${Version}' assimp-utils") or "?"
print("# Benchmark results\n")
print(f"Machine: {cpu or 'unknown CPU'}, {cores} cores, {mem} GiB; {rustc}.")
print(f"Peers: nalgebra {lock_version('nalgebra')}, assimp {assimp}, "
      f"obj2gltf {npm_version('obj2gltf')}, @gltf-transform/cli {npm_version('@gltf-transform/cli')}.")
print("Every comparison below was measured in the same run of `bench/run.sh`; the machines are shared and noisy, so read ratios, not absolute times.\n")

# Poses.
print("## Pose evaluation (batch of 100,000 increasing times, one core unless noted)\n")
print("| case | median time | poses per second | ratio to nalgebra sclerp chain |")
print("|---|---|---|---|")
base = os.path.join(root, "target/criterion/poses")
est = {}
for impl in ["ratmotion", "ratmotion_parallel", "nalgebra_sclerp"]:
    d = os.path.join(base, impl)
    if not os.path.isdir(d):
        continue
    for case in sorted(os.listdir(d)):
        f = os.path.join(d, case, "new/estimates.json")
        if os.path.exists(f):
            est[(impl, case)] = json.load(open(f))["median"]["point_estimate"]
peer = est.get(("nalgebra_sclerp", "cubic_bezier"))
for (impl, case), ns in sorted(est.items()):
    rate = BATCH / (ns * 1e-9)
    ratio = f"{peer / ns:.2f}x" if peer else "-"
    label = {"ratmotion": "ratmotion", "ratmotion_parallel": "ratmotion, 2 threads (rayon)", "nalgebra_sclerp": "nalgebra try_sclerp chain"}[impl]
    print(f"| {label}: {case} | {ns / 1e6:.2f} ms | {rate / 1e6:.1f} M | {ratio} |")
print("\nTargets: cubic Bézier at least 4x the sclerp chain and 50 M poses/s on one core; a second core used for large batches.\n")

# Keys.
keys = json.load(open(os.path.join(work, "keys.json")))
resample = {}
if os.path.exists(os.path.join(work, "resample.txt")):
    for line in open(os.path.join(work, "resample.txt")):
        p = line.split()
        if len(p) >= 3:
            resample[p[0]] = (int(p[1]), float(p[2]))
print("## Keys per tolerance (teapot, tolerance 1e-4 of its diagonal; keys per channel, the largest)\n")
print("| case | tolerance | adaptive LINEAR (error) | adaptive CUBIC (error) | (a) lowest uniform rate (fps) | LINEAR / (a) | CUBIC / (a) | (b) 30 fps (error) | (c) gltf-transform resample of 240 fps (error) |")
print("|---|---|---|---|---|---|---|---|---|")
for c in keys["cases"]:
    u = c["uniform_min"]
    rs = resample.get(c["case"])
    rs_txt = f"{rs[0]} ({rs[1]:.2e}, {rs[1] / c['tolerance']:.0f}x tolerance)" if rs else "-"
    print(f"| {c['case']} | {c['tolerance']:.2e} | {c['linear']['keys']} ({c['linear']['error']:.2e}) | {c['cubic']['keys']} ({c['cubic']['error']:.2e}) "
          f"| {u['keys']} ({u['fps']:.1f}) | {c['linear']['keys'] / u['keys']:.3f} | {c['cubic']['keys'] / u['keys']:.3f} "
          f"| {c['uniform_30']['keys']} ({c['uniform_30']['error']:.2e}) | {rs_txt} |")
t = keys["totals"]
print(f"\nTotals: adaptive LINEAR {t['linear']} and CUBIC {t['cubic']} keys against {t['uniform_min']} for the lowest uniform rates: "
      f"{t['linear'] / t['uniform_min']:.3f} and {t['cubic'] / t['uniform_min']:.3f} (targets: at most 1/3 and 1/20; no LINEAR case above (a), no CUBIC case above 1/8). "
      "Every ratmotion error is within its tolerance (the bake checks it); the 30 fps and resampled columns show where the peers are not.\n")

print("## Growth (bake time, best of 3, and keys)\n")
print("| motion | LINEAR keys | LINEAR ms | CUBIC keys | CUBIC ms |")
print("|---|---|---|---|---|")
for g in keys["growth"]:
    print(f"| {g['motion']} | {g['linear_keys']} | {g['linear_ms']:.1f} | {g['cubic_keys']} | {g['cubic_ms']:.1f} |")

large = {}
sizes = {}
for line in open(os.path.join(work, "large.txt")):
    p = line.split()
    if p and p[0] == "size":
        sizes[os.path.basename(p[1])] = int(p[2])
    elif len(p) == 3:
        large[p[0]] = (float(p[1]), float(p[2]))
if large:
    print("\n## Large files (median of 3 runs: wall time and peak resident memory, GNU time)\n")
    print("| job | wall s | peak MB |\n|---|---|---|")
    for k, (w, m) in large.items():
        print(f"| {k} | {w:.2f} | {m:.0f} |")
    a, r = large.get("assimp_obj"), large.get("ratmotion_obj")
    if a and r:
        print(f"\nOBJ ({sizes.get('big.obj', 0) / 1e6:.0f} MB, 1M triangles) to GLB: ratmotion takes {r[0] / a[0]:.2f} of assimp's wall time and {r[1] / a[1]:.2f} of its peak memory (targets: at most 0.5 and 0.5).")
    c, ca, cs, g = large.get("cp_glb"), large.get("cat_glb"), large.get("cp_sync_glb"), large.get("ratmotion_glb")
    if c and g:
        size_mb = sizes.get("big.glb", 0) / 2**20
        parts = [f"{g[0] / c[0]:.2f}x the time of `cp`"]
        if ca:
            parts.append(f"{g[0] / ca[0]:.2f}x that of `cat` into a new file")
        if cs:
            parts.append(f"{g[0] / cs[0]:.2f}x that of `cp` then `sync` of the copy (ratmotion syncs before renaming into place)")
        print(f"GLB passthrough ({size_mb:.0f} MiB): ratmotion takes {', '.join(parts)}, and peaks at {g[1] / size_mb:.2f}x the file's size (targets: at most 2x and 1.5x).")
