"""The jobs of a ``ratmotion batch`` manifest on a ``dask.distributed`` cluster.

    >>> from dask.distributed import Client
    >>> import ratmotion.dask
    >>> lines = ratmotion.dask.run_manifest("jobs.jsonl", Client("scheduler:8786"))
    >>> sum(l["status"] == "failed" for l in lines)

The manifest is checked on the client exactly as ``batch`` checks it (a malformed one raises
:class:`ratmotion.ManifestError` naming the line, and nothing is submitted); then each job is
one task, which runs it on a worker through the same route as ``batch`` (skipped when its
output is up to date, unless ``force``) and returns its report line. The lines come back in
line order, one per job, as dicts with the keys of ``batch``'s report lines.

A worker that dies while it runs a job (killed, out of memory) does not lose it: the
scheduler runs the task again on another worker (up to ``distributed.scheduler.allowed-
failures`` times), and since outputs are written to a temporary file and renamed into place,
the dead worker leaves no partial output (at most a hidden ``.ratmotion-*.tmp`` file beside
it). A job that the dead worker had finished (output and record written) before it could
return is found up to date by the retry and reported ``"skipped"``, with the recorded summary;
so is one whose result the dead worker held (the scheduler runs it again for the client).
A job whose workers kept dying gets a ``"failed"`` line with exit 2 naming the cause.

The workers must see the manifest and its files at the same paths (a shared file system):
the manifest's path is made absolute on the client.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from typing import Any, Dict, List, Optional, Tuple

from . import ManifestError, _ratmotion

__all__ = ["run_manifest", "manifest_jobs", "run_job"]


def manifest_jobs(path: Any, shard: Optional[Tuple[int, int]] = None) -> List[Dict[str, Any]]:
    """The jobs of a manifest as ``batch`` checks them (the shard's only, for ``(K, N)``):
    dicts with ``line`` (from 0), ``command``, ``input``, ``output`` and ``text`` (the line)."""
    ok, payload = _ratmotion.manifest_jobs(os.fspath(path), shard)
    if not ok:
        raise ManifestError(payload)
    return json.loads(payload)


def run_job(manifest: str, line: int, text: str, force: bool = False) -> Dict[str, Any]:
    """Runs one job of a manifest as ``batch`` does and returns its report line (a task)."""
    ok, payload = _ratmotion.run_manifest_line(manifest, line, text, force)
    if not ok:
        raise ManifestError(payload)
    return json.loads(payload)


def _lost(job: Dict[str, Any], error: BaseException) -> Dict[str, Any]:
    """The report line of a job that no worker could finish."""
    return {
        "line": job["line"],
        "command": job["command"],
        "input": job["input"],
        "output": job["output"],
        "status": "failed",
        "exit": 2,
        "seconds": 0.0,
        "summary": None,
        "error": f"dask: {type(error).__name__}: {error}",
    }


def run_manifest(
    path: Any,
    client: Any,
    *,
    force: bool = False,
    shard: Optional[Tuple[int, int]] = None,
    retries: int = 2,
    report: Any = None,
) -> List[Dict[str, Any]]:
    """Submits one task per job of the manifest at ``path`` to the ``dask.distributed``
    ``client`` and gathers their report lines, in line order, one per job.

    ``force`` redoes jobs that are up to date; ``shard=(K, N)`` takes the jobs whose line
    ``i`` has ``i % N == K``; ``retries`` is passed to ``client.submit`` for a task that
    raises (a job that fails does not raise: it gives a ``"failed"`` line); ``report``, a
    path, gets the lines as JSON lines too, as ``batch --report`` writes them.
    """
    manifest = os.path.abspath(os.fspath(path))
    jobs = manifest_jobs(manifest, shard)
    run_id = uuid.uuid4().hex[:12]
    futures = [
        client.submit(
            run_job,
            manifest,
            job["line"],
            job["text"],
            force,
            key=f"ratmotion-{run_id}-line-{job['line']}",
            pure=False,
            retries=retries,
        )
        for job in jobs
    ]
    from distributed import wait

    wait(futures)
    # A task that finished on a worker which has died since lost its result with it, and the
    # scheduler runs it again (the client still holds its future): ``wait`` saw it finished, but
    # it is "lost" or "pending" now. Wait until none is.
    while True:
        again = [f for f in futures if f.status in ("lost", "pending")]
        if not again:
            break
        wait(again)
    finished = [f for f in futures if f.status == "finished"]
    # One transfer for all the finished lines; a lost job's error is asked of its future.
    results = dict(zip((f.key for f in finished), client.gather(finished)))
    lines: List[Dict[str, Any]] = []
    for job, future in zip(jobs, futures):
        if future.key in results:
            lines.append(results[future.key])
            continue
        try:
            # Lost since the gather above (a worker died just then): its result once run again.
            lines.append(future.result())
        except Exception as error:  # KilledWorker after too many deaths, or a task that raised
            lines.append(_lost(job, error))
    if report is not None:
        tmp = f"{os.fspath(report)}.{os.getpid()}.{time.time_ns()}.tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            for line in lines:
                f.write(json.dumps(line, separators=(",", ":")) + "\n")
        os.replace(tmp, report)
    return lines
