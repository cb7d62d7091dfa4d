"""Shared fixtures: the repository's files, the command-line binary run as a process (the
independent route every test compares with), and small animated files it bakes."""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FIXTURES = REPO / "fixtures"
BAD = REPO / "tests" / "bad"


def binary() -> Path:
    """The ratmotion binary: $RATMOTION_BIN, else the release build of the target folder."""
    if os.environ.get("RATMOTION_BIN"):
        return Path(os.environ["RATMOTION_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "ratmotion"


class Cli:
    """Runs the binary; `json` parses its --json report."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def run(self, args, cwd=None) -> subprocess.CompletedProcess:
        return subprocess.run(
            [str(self.path), *map(str, args)], cwd=cwd, capture_output=True, text=True
        )

    def ok(self, args, cwd=None) -> subprocess.CompletedProcess:
        p = self.run(args, cwd)
        assert p.returncode == 0, p.stderr
        return p

    def json(self, args, cwd=None):
        return json.loads(self.ok([*args, "--json"], cwd).stdout)

    def error(self, args, cwd=None) -> str:
        """The message of a run that exits 2, without `ratmotion: error: `."""
        p = self.run(args, cwd)
        assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
        text = p.stderr.rstrip()
        return text[len("ratmotion: error: "):] if text.startswith("ratmotion: error: ") else text


@pytest.fixture(scope="session")
def cli() -> Cli:
    path = binary()
    assert path.is_file(), f"{path}: build the binary first (cargo build --release)"
    return Cli(path)


@pytest.fixture(scope="session")
def animated(cli, tmp_path_factory) -> Path:
    """The hierarchy fixture with its targets' motions, baked by the command line."""
    out = tmp_path_factory.mktemp("animated") / "h.glb"
    cli.ok(["bake", FIXTURES / "hierarchy.glb", "--motion", FIXTURES / "hierarchy_targets.json", "-o", out])
    return out


@pytest.fixture(scope="session")
def teapot(cli, tmp_path_factory) -> Path:
    """The teapot under the paper's Fig. 5 motion, baked densely (600 fps) by the command
    line: a file with many keys to re-key."""
    out = tmp_path_factory.mktemp("teapot") / "teapot_dense.glb"
    cli.ok(["bake", FIXTURES / "teapot.obj", "--motion", FIXTURES / "paper" / "fig5.json",
            "-o", out, "--dense", "--fps", "600"])
    return out
