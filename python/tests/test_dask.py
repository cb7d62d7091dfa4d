"""40 jobs on the repository's fixtures, some meant to fail, run three ways: one command line
call per job (serial), `ratmotion batch --jobs 2`, and `ratmotion.dask.run_manifest` on a
LocalCluster of 2 worker processes, one of which is killed mid-run. Every job is reported
exactly once, the outputs of all three are byte-identical, and nothing partial is left."""

import json
import os
import shutil
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

import ratmotion
from conftest import BAD, FIXTURES

SPECS = ["fig1a", "fig1b", "fig2a", "fig2b", "fig3a", "fig3b", "fig4", "fig5", "fig6"]
POSITIONAL = {"bake": "input", "reduce": "input", "verify": "output", "info": "file", "fit": "input"}


def make_jobs(cli, lib: Path):
    """The manifest's 40 jobs (inputs as absolute paths, outputs relative), and the inputs they
    re-key, baked here by the command line."""
    inputs = lib / "in"
    inputs.mkdir()
    teapot = str(FIXTURES / "teapot.obj")
    dense = []
    for spec in ["fig1a", "fig2a", "fig5", "fig6"]:
        path = inputs / f"{spec}_dense.glb"
        cli.ok(["bake", teapot, "--motion", FIXTURES / "paper" / f"{spec}.json", "-o", path,
                "--dense", "--fps", "600"])
        dense.append(str(path))
    h = inputs / "h.glb"
    cli.ok(["bake", FIXTURES / "hierarchy.glb", "--motion", FIXTURES / "hierarchy_targets.json", "-o", h])
    jobs = []
    for spec in SPECS:
        motion = str(FIXTURES / "paper" / f"{spec}.json")
        jobs.append({"command": "bake", "input": teapot, "motion": motion, "output": f"out/{spec}.glb"})
        jobs.append({"command": "bake", "input": teapot, "motion": motion, "output": f"out/{spec}_cubic.glb",
                     "interpolation": "cubic", "tolerance": 1e-3})
    jobs.append({"command": "bake", "input": str(FIXTURES / "hierarchy.glb"),
                 "motion": str(FIXTURES / "hierarchy_targets.json"), "output": "out/h.gltf"})
    for path in dense:
        stem = Path(path).stem
        jobs.append({"command": "reduce", "input": path, "output": f"out/{stem}_r.glb", "tolerance": 1e-4})
        jobs.append({"command": "reduce", "input": path, "output": f"out/{stem}_c.glb", "interpolation": "cubic"})
        jobs.append({"command": "reduce", "input": path, "output": f"out/{stem}_b.glb", "player": "blender",
                     "tolerance": 1e-6})
    jobs.append({"command": "reduce", "input": str(h), "output": "out/h_r.glb", "player": "blender"})
    verify = {"command": "verify", "output": str(h), "motion": str(FIXTURES / "hierarchy_targets.json"),
              "input": str(FIXTURES / "hierarchy.glb")}
    jobs += [verify, {**verify, "player": "blender"}, {**verify, "tolerance": 1e-12}]
    jobs.append({"command": "info", "file": str(h)})
    # Meant to fail: a missing input, bad specs, an OBJ given to reduce.
    jobs.append({"command": "bake", "input": str(lib / "missing.obj"), "motion": str(FIXTURES / "paper" / "fig5.json"),
                 "output": "out/missing.glb"})
    for bad in ["nan.json", "zero_weight.json"]:
        jobs.append({"command": "bake", "input": teapot, "motion": str(BAD / bad), "output": f"out/{bad}.glb"})
    jobs.append({"command": "reduce", "input": teapot, "output": "out/obj.glb"})
    assert len(jobs) == 40
    return jobs


def cli_args(job, folder: Path):
    """The command line of a manifest's job, written out here (an independent route from the
    Rust one): the positional first, `-o` for an output, a flag per other key."""
    command = job["command"]
    positional = POSITIONAL[command]
    args = [command, job[positional]]
    for key, value in job.items():
        if key in ("command", positional):
            continue
        flag = "--" + key.replace("_", "-")
        if key == "output":
            args += ["-o", folder / value]
        elif value is True:
            args.append(flag)
        else:
            args += [flag, str(value)]
    return args


def write_manifest(folder: Path, jobs):
    folder.mkdir(parents=True)
    path = folder / "jobs.jsonl"
    path.write_text("".join(json.dumps(j) + "\n" for j in jobs))
    return path


def outputs(folder: Path):
    """Every file under `folder/out`, by its path below `folder`."""
    out = folder / "out"
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()} if out.exists() else {}


@pytest.fixture(scope="module")
def library(cli, tmp_path_factory):
    lib = tmp_path_factory.mktemp("library")
    jobs = make_jobs(cli, lib)
    serial = lib / "serial"
    (serial / "out").mkdir(parents=True)
    exits = [cli.run(cli_args(j, serial)).returncode for j in jobs]
    return lib, jobs, exits, outputs(serial)


def check_outputs(folder: Path, expected):
    """The outputs equal the serial run's, byte for byte; beside them only the resume records
    and, from a killed worker, hidden temporary files."""
    got = outputs(folder)
    records = {k for k in got if k.endswith(".ratmotion.json")}
    temporaries = {k for k in got if Path(k).name.startswith(".ratmotion-") and k.endswith(".tmp")}
    produced = {k: v for k, v in got.items() if k not in records | temporaries}
    assert sorted(produced) == sorted(expected)
    for name, data in expected.items():
        assert produced[name] == data, name
    assert {r[: -len(".ratmotion.json")] for r in records} <= set(expected)


def test_batch_runs_the_library_as_the_serial_cli_does(cli, library):
    lib, jobs, exits, expected = library
    manifest = write_manifest(lib / "batch", jobs)
    p = cli.run(["batch", manifest, "--jobs", "2"])
    assert p.returncode == 1, p.stderr  # some jobs are meant to fail
    lines = [json.loads(l) for l in p.stdout.splitlines()]
    assert [l["line"] for l in lines] == list(range(40))
    assert [l["exit"] for l in lines] == exits
    assert {e for e in exits} == {0, 1, 2}
    assert [l["status"] for l in lines] == ["ok" if e == 0 else "failed" for e in exits]
    check_outputs(lib / "batch", expected)
    again = cli.run(["batch", manifest, "--jobs", "2"])
    statuses = [json.loads(l)["status"] for l in again.stdout.splitlines()]
    written = [j["command"] in ("bake", "reduce") for j in jobs]
    assert statuses == ["skipped" if w and e == 0 else ("ok" if e == 0 else "failed") for w, e in zip(written, exits)]
    (lib / "batch" / "report.jsonl").write_text(p.stdout)


def test_dask_runs_the_library_with_a_worker_killed_mid_run(cli, library):
    distributed = pytest.importorskip("dask.distributed")
    import ratmotion.dask

    lib, jobs, exits, expected = library
    manifest = write_manifest(lib / "dask", jobs)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
        result = {}
        runner = threading.Thread(target=lambda: result.update(lines=ratmotion.dask.run_manifest(manifest, client)))
        runner.start()
        out = lib / "dask" / "out"
        killed = None
        deadline = time.monotonic() + 300
        while killed is None and runner.is_alive() and time.monotonic() < deadline:
            done = len(list(out.glob("*.ratmotion.json"))) if out.exists() else 0
            busy = [w for w, keys in client.processing().items() if keys and w in pids]
            if done >= 6 and busy:
                killed = (busy[0], pids[busy[0]], done)
                os.kill(pids[busy[0]], signal.SIGKILL)
            time.sleep(0.02)
        runner.join(600)
        assert killed is not None, "the run ended before a worker could be killed mid-run"
        print(f"killed worker {killed[0]} (pid {killed[1]}) after {killed[2]} outputs")
        assert killed[2] < 30, killed
        # The nanny brought a worker back; the killed one is gone.
        assert killed[1] not in client.run(os.getpid).values()
    lines = result["lines"]
    assert [l["line"] for l in lines] == list(range(40)), "every job reported exactly once"
    assert [l["exit"] for l in lines] == exits
    check_outputs(lib / "dask", expected)
    # The same report lines as batch's, but for the seconds and the folder of the outputs; a
    # job that the killed worker had finished, record written, before it could return is
    # found up to date on the retry: "skipped", with the recorded summary.
    report = lib / "batch" / "report.jsonl"
    if report.exists():
        batch = [json.loads(l) for l in report.read_text().splitlines()]

        def same(line, folder):
            line = {k: v for k, v in line.items() if k not in ("seconds", "status")}
            return json.dumps(line, sort_keys=True).replace(str(lib / folder), "DIR")

        for b, d in zip(batch, lines):
            assert same(b, "batch") == same(d, "dask"), b["line"]
            assert d["status"] == b["status"] or (b["status"], d["status"]) == ("ok", "skipped")
