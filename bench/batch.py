"""200 small jobs three ways: 200 command line calls in a shell loop, `ratmotion batch --jobs
2`, and `ratmotion.dask.run_manifest` on a LocalCluster of 2 worker processes; medians of
`--runs` runs each, as ratios, written to bench/BATCH.md.

The jobs: small bakes of the hierarchy fixture and re-keyings of a small dense bake of the
teapot (Fig. 5 at 30 fps), each to its own output, every run from scratch (`--force`,
`force=True`). Usage: python bench/batch.py BINARY [--runs N] [--out FILE].
"""

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIX = ROOT / "fixtures"


def jobs(work: Path, n: int):
    """The jobs, in three kinds taken in turn, as manifest lines."""
    dense = str(work / "in" / "teapot_dense.glb")
    hierarchy, targets = str(FIX / "hierarchy.glb"), str(FIX / "hierarchy_targets.json")
    kinds = [
        lambda i: {"command": "bake", "input": hierarchy, "motion": targets, "output": f"out/d{i}.glb",
                   "dense": True, "fps": 30},
        lambda i: {"command": "bake", "input": hierarchy, "motion": str(FIX / "paper" / "fig1a.json"),
                   "output": f"out/c{i}.glb", "interpolation": "cubic"},
        lambda i: {"command": "reduce", "input": dense, "output": f"out/r{i}.glb", "tolerance": 1e-4},
    ]
    return [kinds[i % 3](i) for i in range(n)]


def shell_loop(job, folder: Path) -> str:
    """The command line of a job, written out here: the input, `-o` for the output, a flag per
    other key, and `--quiet`."""
    args = [job["command"], job["input"]]
    for key, value in job.items():
        if key in ("command", "input"):
            continue
        if key == "output":
            args += ["-o", str(folder / value)]
        elif value is True:
            args.append("--" + key)
        else:
            args += ["--" + key, str(value)]
    return " ".join(f"'{a}'" for a in args + ["--quiet"])


def runs(times):
    return ", ".join(f"{t:.2f}" for t in times)


def timed(f):
    start = time.perf_counter()
    f()
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=200)
    ap.add_argument("--out", default=str(ROOT / "bench" / "BATCH.md"))
    a = ap.parse_args()
    load = os.getloadavg()[0]
    work = ROOT / "bench" / "work" / "batch"
    shutil.rmtree(work, ignore_errors=True)
    (work / "in").mkdir(parents=True)
    subprocess.run([a.binary, "bake", str(FIX / "teapot.obj"), "--motion", str(FIX / "paper" / "fig5.json"),
                    "-o", str(work / "in" / "teapot_dense.glb"), "--dense", "--fps", "30", "--quiet"], check=True)
    js = jobs(work, a.jobs)
    for name in ["loop", "batch", "dask"]:
        (work / name / "out").mkdir(parents=True)
    manifest = work / "batch" / "jobs.jsonl"
    manifest.write_text("".join(json.dumps(j) + "\n" for j in js))
    dask_manifest = work / "dask" / "jobs.jsonl"
    shutil.copy(manifest, dask_manifest)
    script = work / "loop.sh"
    script.write_text("set -e\n" + "".join(f"'{a.binary}' {shell_loop(j, work / 'loop')}\n" for j in js))

    def run_loop():
        subprocess.run(["bash", str(script)], check=True)

    def run_batch():
        subprocess.run([a.binary, "batch", str(manifest), "--jobs", "2", "--force",
                        "--report", str(work / "batch" / "report.jsonl")], check=True)

    # The routes take turns in each run, so that a change of load on a shared machine falls on
    # all of them alike.
    loop, batch, dask = [], [], []
    dask_note = ""
    try:
        from dask.distributed import Client, LocalCluster
        import ratmotion.dask
    except ImportError as e:
        LocalCluster = None
        dask_note = f"Dask not measured: {e} (run python/run_tests.sh first, and this with python/.venv/bin/python)"
    if LocalCluster is None:
        for _ in range(a.runs):
            loop.append(timed(run_loop))
            batch.append(timed(run_batch))
    else:
        with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            ratmotion.dask.run_manifest(dask_manifest, client, force=True)  # warm: workers import ratmotion
            for _ in range(a.runs):
                loop.append(timed(run_loop))
                batch.append(timed(run_batch))
                dask.append(timed(lambda: ratmotion.dask.run_manifest(dask_manifest, client, force=True)))
    for j in js:
        b = (work / "batch" / j["output"]).read_bytes()
        assert b == (work / "loop" / j["output"]).read_bytes(), j
        if dask:
            assert b == (work / "dask" / j["output"]).read_bytes(), j

    m_loop, m_batch = statistics.median(loop), statistics.median(batch)
    rows = [
        f"| {a.jobs} CLI calls in a shell loop | {m_loop:.3f} s ({runs(loop)}) | 1.00 |",
        f"| `batch --jobs 2` | {m_batch:.3f} s ({runs(batch)}) | {m_batch / m_loop:.2f} |",
    ]
    ratios = {"batch_over_loop": m_batch / m_loop}
    if dask:
        m_dask = statistics.median(dask)
        rows.append(f"| `ratmotion.dask.run_manifest`, LocalCluster of 2 worker processes | {m_dask:.3f} s ({runs(dask)}) | "
                    f"{m_dask / m_loop:.2f} ({m_dask / m_batch:.2f} of `batch --jobs 2`) |")
        ratios["dask_over_batch"] = m_dask / m_batch
    text = "\n".join([
        "# Batch benchmark",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; Python "
        f"{platform.python_version()}. Made by `bash bench/batch.sh` ({a.runs} runs each, medians; the "
        "machine is shared and noisy, so read ratios, not absolute times).",
        "",
        f"{a.jobs} small jobs (10 to 20 ms each as a command line call), each to its own output, from "
        "scratch every run, three kinds in turn: a dense bake (`--dense --fps 30`) of the hierarchy fixture "
        "with its targets' motions, a cubic bake of Fig. 1a on it, and a re-keying (`reduce --tolerance "
        "1e-4`) of the teapot's Fig. 5 motion baked densely at 30 fps. The outputs of the three routes are "
        f"checked byte-identical. Load average at the start: {load:.2f} (another build may "
        "share the cores).",
        "",
        "| route | median wall time (runs) | ratio to the shell loop |",
        "|---|---|---|",
        *rows,
        "",
        "Targets: `batch --jobs 2` at most 0.6 of the shell loop (no process per job, two jobs at once); "
        "the Dask ratio to `batch --jobs 2` is its overhead (a task per job, the scheduler, pickling the "
        "report lines), measured with the cluster already started and warm.",
        "",
        dask_note,
    ]).rstrip() + "\n"
    Path(a.out).write_text(text)
    print(text)
    print(json.dumps(ratios))


if __name__ == "__main__":
    sys.exit(main())
