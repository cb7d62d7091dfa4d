"""ratmotion: exact rational rigid-body motions, baked into glTF animations, from Python.

Each function runs one ``ratmotion`` command in this process, through the command line's own
argument parsing and checks, and returns the dict that the command's ``--json`` prints:

    >>> import ratmotion
    >>> summary = ratmotion.reduce("in.glb", "out.glb", tolerance=1e-4, interpolation="cubic")
    >>> summary["animations"][0]["keys_after"]

Arguments: the command line's positional arguments in order, where the output (``-o``)
counts as the second positional (``bake``, ``reduce``, ``fit``; ``verify_against`` takes the
file re-keyed from second), and every option as a keyword named after its long flag with
``-`` written ``_``: ``tolerance=1e-4`` is ``--tolerance 1e-4``, ``embed=True`` is
``--embed`` (``False`` and ``None`` leave a flag out), a list repeats the flag
(``animation=["a", "b"]``; ``point=[[x, y, z], ...]`` is ``--point x y z`` per point).
Paths are strings or ``os.PathLike``, relative to the current folder.

Errors raise subclasses of :class:`Error` with the command line's message: bad input, an
I/O error or bad arguments (exit 2) raise :class:`BadInputError` (:class:`UsageError` for
arguments refused before any file is read, an unknown keyword included); a verification
beyond the tolerance or not proven (exit 1) raises :class:`VerificationError` or
:class:`NotProvenError`, which carry the report as ``.summary``.

The GIL is released while a command runs, so threads run commands in parallel.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import sys
import tempfile
import warnings
from typing import Any, Dict, List, Optional

from . import _ratmotion

__version__ = _ratmotion.__version__

__all__ = [
    "Error",
    "BadInputError",
    "UsageError",
    "ManifestError",
    "VerificationError",
    "NotProvenError",
    "RatmotionWarning",
    "bake",
    "reduce",
    "verify",
    "verify_against",
    "fit",
    "info",
    "trajectory",
    "frames",
    "run",
]


class Error(Exception):
    """Any failure of a ratmotion command; ``exit_code`` is the command line's exit code."""

    exit_code: int = 2

    def __init__(self, message: str, exit_code: Optional[int] = None) -> None:
        super().__init__(message)
        self.message = message
        if exit_code is not None:
            self.exit_code = exit_code


class BadInputError(Error):
    """Bad input or an I/O error: the command line's exit code 2. The message names the
    file and the place, as the command line's does."""

    exit_code = 2


class UsageError(BadInputError):
    """Arguments refused before any file is read (clap's message for an unknown keyword or a
    missing argument; the job's for a value out of range): exit code 2."""


class ManifestError(BadInputError):
    """A batch manifest that cannot be run, naming the manifest and the line: exit code 2."""


class VerificationError(Error):
    """A verification beyond the tolerance (the command line's exit code 1). ``summary`` is
    the report (the dict ``verify --json`` prints)."""

    exit_code = 1

    def __init__(self, message: str, summary: Dict[str, Any]) -> None:
        super().__init__(message, 1)
        self.summary = summary


class NotProvenError(VerificationError):
    """A verification sampled within the tolerance whose certified bound is not (exit code
    1, ``NOT PROVEN``)."""


class RatmotionWarning(UserWarning):
    """A warning the command line prints on standard error (``bake`` without ``quiet``)."""


def _value(key: str, v: Any) -> Any:
    """A keyword's value as JSON: paths as strings, numpy scalars and arrays as numbers and
    lists, a float that is not finite as the text the command line would read."""
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    if hasattr(v, "tolist") and not isinstance(v, numbers.Number):
        return _value(key, v.tolist())
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real):
        f = float(v)
        return f if math.isfinite(f) else repr(f)
    if isinstance(v, (list, tuple)):
        return [_value(key, x) for x in v]
    raise TypeError(f"{key}: expected a string, a path, a number, a bool, None or a list")


def run(command: str, /, **arguments: Any) -> Any:
    """Runs ``command`` with its arguments by name (positionals by their names in ``--help``:
    ``input``, ``file``, ``output``), as a batch manifest line writes them, and returns what
    its ``--json`` prints (``None`` for a command without a report)."""
    keys = {k: _value(k, v) for k, v in arguments.items()}
    kind, exit_code, text, message, warned = _ratmotion.run(command, json.dumps(keys))
    if kind == "usage":
        raise UsageError(message)
    if kind == "error":
        raise BadInputError(message)
    for w in warned:
        warnings.warn(w, RatmotionWarning, stacklevel=3)
    summary = json.loads(text) if text.strip() else None
    if exit_code == 1:
        if isinstance(summary, dict) and summary.get("outcome") == "unproven":
            raise NotProvenError(message or "NOT PROVEN", summary)
        raise VerificationError(message or "FAILED", summary)
    return summary


def bake(input: Any, output: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion bake INPUT --motion SPEC -o OUTPUT``: bakes the motions of a spec into a
    glTF animation on a mesh (``.obj``, ``.gltf`` or ``.glb``) and returns the summary.

    ``motion`` (the spec) is required; options: ``interpolation`` (``"linear"``,
    ``"cubic"``), ``tolerance``, ``player`` (``"gltf"``, ``"blender"``), ``rotations``
    (``"float"``, ``"short"``), ``dense`` with ``fps``, ``embed``, ``quiet``.

    >>> ratmotion.bake("teapot.obj", "teapot.glb", motion="fig5.json")["channels"][0]["keys"]
    """
    return run("bake", input=input, output=output, **options)


def reduce(input: Any, output: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion reduce INPUT -o OUTPUT``: re-keys a glTF file's animations within a
    tolerance of how it plays now, and returns the summary.

    Options: ``tolerance``, ``interpolation``, ``player``, ``rotations``, ``animation`` (a
    name or a list of names), ``quiet``.

    >>> ratmotion.reduce("in.glb", "out.glb", tolerance=1e-4, interpolation="cubic")
    """
    return run("reduce", input=input, output=output, **options)


def verify(output: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion verify OUTPUT --motion SPEC --input INPUT``: plays a baked file back and
    compares it with the exact motion; returns the report when it passes.

    ``motion`` and ``input`` are required; options: ``tolerance``, ``player``. Raises
    :class:`VerificationError` (``FAILED``) or :class:`NotProvenError` with the report as
    ``.summary`` where the command line exits 1.

    >>> ratmotion.verify("teapot.glb", motion="fig5.json", input="teapot.obj")["outcome"]
    'within'
    """
    return run("verify", output=output, **options)


def verify_against(output: Any, against: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion verify OUTPUT --against INPUT``: plays a re-keyed file and the file it was
    re-keyed from, and compares them; returns the report when it passes.

    Options: ``animation`` (a name or a list), ``tolerance``, ``player``. Raises as
    :func:`verify` does.

    >>> ratmotion.verify_against("out.glb", "in.glb", tolerance=1e-4)["outcome"]
    """
    return run("verify", output=output, against=against, **options)


def fit(input: Any, output: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion fit INPUT --node NAME -o SPEC.json``: fits an animated node's motion as an
    exact B-spline motion spec (written to ``output``) and returns the report.

    ``node`` is required; options: ``animation``, ``tolerance``, ``degree``.

    >>> ratmotion.fit("walk.glb", "walk.json", node="hips", degree=3)["controls"]
    """
    return run("fit", input=input, output=output, **options)


def info(file: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion info FILE --json``: nodes, animations, channels, key counts,
    interpolation and duration of a glTF file.

    >>> ratmotion.info("teapot.glb")["animations"][0]["duration"]
    3.0
    """
    return run("info", file=file, **options)


def _through_file(command: str, name: str, options: Dict[str, Any]) -> Any:
    """Runs a command that writes JSON to ``-o`` into a temporary file and reads it."""
    with tempfile.TemporaryDirectory(prefix="ratmotion-") as tmp:
        path = os.path.join(tmp, name)
        run(command, **{**options, "output": path})
        with open(path, encoding="utf-8") as f:
            return json.load(f)


def trajectory(motion: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion trajectory --motion SPEC --point X Y Z -o OUT.json``: the exact trajectory
    of model points as rational Bézier pieces; returns the document the command writes (and
    writes it to ``output`` too when given).

    ``point`` is required: ``[x, y, z]`` or a list of them. Option: ``scene``.

    >>> doc = ratmotion.trajectory("fig5.json", point=[1, -2, 0.5])
    >>> doc["motions"][0]["pieces"][0]["degree"]
    6
    """
    options = dict(options)
    points = _value("point", options.get("point"))
    if isinstance(points, list) and points and not isinstance(points[0], list):
        options["point"] = [points]  # one point given as [x, y, z]
    output = options.pop("output", None)
    if output is None or os.fspath(output) == "-":
        doc = _through_file("trajectory", "trajectory.json", {"motion": motion, **options})
        if output is not None:
            json.dump(doc, sys.stdout, indent=2)
            sys.stdout.write("\n")
        return doc
    run("trajectory", motion=motion, output=output, **options)
    with open(output, encoding="utf-8") as f:
        return json.load(f)


def frames(motion: Any, **options: Any) -> Dict[str, Any]:
    """``ratmotion frames --motion SPEC (--fps F | --at TIMES) -o OUT``: every motion of a
    spec sampled frame by frame, as numpy arrays.

    ``fps`` or ``at`` (a file of times) is required; option: ``scene``; with ``output`` (and
    ``format``) the command's file is written too. Returns ``{"fps": F or None, "motions":
    [{"name", "target", "times": (n,), "translations": (n, 3), "quaternions": (n, 4) as [x,
    y, z, w], "matrices": (n, 4, 4)}]}``, the matrices indexed ``[frame, row, column]``.

    >>> f = ratmotion.frames("fig5.json", fps=30)
    >>> f["motions"][0]["matrices"].shape
    (91, 4, 4)
    """
    import numpy as np

    options = dict(options)
    if options.get("output") is not None:
        run("frames", motion=motion, **options)
    options.pop("output", None)
    options.pop("format", None)
    doc = _through_file("frames", "frames.json", {"motion": motion, **options})
    motions: List[Dict[str, Any]] = []
    for m in doc["motions"]:
        fr = m["frames"]
        n = len(fr)
        motions.append(
            {
                "name": m["name"],
                "target": m["target"],
                "times": np.array([f["time"] for f in fr], dtype=np.float64),
                "translations": np.array([f["translation"] for f in fr], dtype=np.float64).reshape(n, 3),
                "quaternions": np.array([f["rotation"] for f in fr], dtype=np.float64).reshape(n, 4),
                # Column-major in the file: element (row r, column c) is at 4 c + r.
                "matrices": np.array([f["matrix"] for f in fr], dtype=np.float64)
                .reshape(n, 4, 4)
                .transpose(0, 2, 1)
                .copy(),
            }
        )
    return {"fps": doc["fps"], "motions": motions}
