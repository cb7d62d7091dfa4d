"""The extension module: the command line's in-process route and batch's job runner."""

from os import PathLike
from typing import List, Literal, Optional, Tuple, Union

__version__: str

def run(
    command: str, keys: str
) -> Tuple[Literal["ok", "usage", "error"], int, str, Optional[str], List[str]]:
    """Runs `command` with its arguments by name (a JSON object): (kind, exit, --json text,
    message, warnings)."""

def manifest_jobs(
    path: Union[str, PathLike[str]], shard: Optional[Tuple[int, int]] = None
) -> Tuple[bool, str]:
    """The checked jobs of a manifest as a JSON list, or (False, message)."""

def run_manifest_line(
    path: Union[str, PathLike[str]], line: int, text: str, force: bool = False
) -> Tuple[bool, str]:
    """Runs one manifest line as batch does: (True, report line JSON) or (False, message)."""

def record_path(output: Union[str, PathLike[str]]) -> str:
    """The resume record beside an output (OUTPUT.ratmotion.json)."""
