"""Type stubs for ratmotion: each function runs one command in-process and returns the dict
its --json prints. Positionals are the command line's, in order, with the output (-o) second
where there is one; options are keywords named after the long flags (`-` written `_`)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

Path = Union[str, PathLike[str]]
Interpolation = Literal["linear", "cubic"]
Player = Literal["gltf", "blender"]
Rotations = Literal["float", "short"]
Point = Sequence[float]
Summary = Dict[str, Any]

class Error(Exception):
    """Any failure of a command; `exit_code` is the command line's."""

    message: str
    exit_code: int
    def __init__(self, message: str, exit_code: Optional[int] = ...) -> None: ...

class BadInputError(Error):
    """Bad input or an I/O error (exit 2)."""

class UsageError(BadInputError):
    """Arguments refused before any file is read, unknown keywords included (exit 2)."""

class ManifestError(BadInputError):
    """A batch manifest that cannot be run, naming the line (exit 2)."""

class VerificationError(Error):
    """A verification beyond the tolerance (exit 1); `summary` is the report."""

    summary: Summary
    def __init__(self, message: str, summary: Summary) -> None: ...

class NotProvenError(VerificationError):
    """Sampled within the tolerance, certified bound beyond it (exit 1)."""

class RatmotionWarning(UserWarning):
    """A warning the command line prints on standard error."""

class FramesMotion(TypedDict):
    name: Optional[str]
    target: Optional[str]
    times: npt.NDArray[np.float64]
    """(n,) seconds."""
    translations: npt.NDArray[np.float64]
    """(n, 3)."""
    quaternions: npt.NDArray[np.float64]
    """(n, 4), [x, y, z, w], unit and sign-continuous."""
    matrices: npt.NDArray[np.float64]
    """(n, 4, 4), indexed [frame, row, column]."""

class Frames(TypedDict):
    fps: Optional[float]
    motions: List[FramesMotion]

def run(command: str, /, **arguments: Any) -> Any:
    """Any command with its arguments by name (positionals by their --help names)."""

def bake(
    input: Path,
    output: Path,
    *,
    motion: Path,
    interpolation: Interpolation = ...,
    tolerance: Optional[float] = ...,
    player: Player = ...,
    rotations: Rotations = ...,
    dense: bool = ...,
    fps: Optional[float] = ...,
    embed: bool = ...,
    quiet: bool = ...,
) -> Summary:
    """`ratmotion bake INPUT --motion SPEC -o OUTPUT`."""

def reduce(
    input: Path,
    output: Path,
    *,
    tolerance: Optional[float] = ...,
    interpolation: Interpolation = ...,
    player: Player = ...,
    rotations: Rotations = ...,
    animation: Union[str, Sequence[str], None] = ...,
    quiet: bool = ...,
) -> Summary:
    """`ratmotion reduce INPUT -o OUTPUT`."""

def verify(
    output: Path,
    *,
    motion: Path,
    input: Path,
    tolerance: Optional[float] = ...,
    player: Player = ...,
) -> Summary:
    """`ratmotion verify OUTPUT --motion SPEC --input INPUT`; raises VerificationError or
    NotProvenError where the command line exits 1."""

def verify_against(
    output: Path,
    against: Path,
    *,
    animation: Union[str, Sequence[str], None] = ...,
    tolerance: Optional[float] = ...,
    player: Player = ...,
) -> Summary:
    """`ratmotion verify OUTPUT --against INPUT`; raises as verify does."""

def fit(
    input: Path,
    output: Path,
    *,
    node: str,
    animation: Optional[str] = ...,
    tolerance: Optional[float] = ...,
    degree: int = ...,
) -> Summary:
    """`ratmotion fit INPUT --node NAME -o SPEC.json`."""

def info(file: Path) -> Summary:
    """`ratmotion info FILE --json`."""

def trajectory(
    motion: Path,
    *,
    point: Union[Point, Sequence[Point], npt.ArrayLike],
    scene: Optional[Path] = ...,
    output: Optional[Path] = ...,
) -> Summary:
    """`ratmotion trajectory --motion SPEC --point X Y Z... -o OUT.json`: the document."""

def frames(
    motion: Path,
    *,
    fps: Optional[float] = ...,
    at: Optional[Path] = ...,
    scene: Optional[Path] = ...,
    output: Optional[Path] = ...,
    format: Optional[Literal["json", "csv"]] = ...,
) -> Frames:
    """`ratmotion frames --motion SPEC (--fps F | --at TIMES)`: numpy arrays per motion."""
