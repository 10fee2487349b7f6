"""JSON output shared by the library and the CLI: strict (NaN and ±inf written as null), NumPy-aware, atomic.

Every JSON file rtg writes goes through :func:`write_json`, every JSON line through :func:`dumps`, so that
strict parsers (jq, JavaScript, ``json.loads(..., parse_constant=...)``) read them. :func:`atomic_path`
is the one temp-file-then-rename helper for other files (checkpoints, CSV), and :func:`complete_lines` the one
reader of the JSON-lines checkpoints that long runs append to.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_json", "dumps", "to_strict", "atomic_path", "complete_lines"]


def to_strict(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None, recursively.

    NumPy scalars and arrays become Python numbers and lists, tuples become lists and paths strings; other
    objects are returned unchanged (``json.dumps`` refuses what it cannot write).
    """
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, (str, int, bool)) or obj is None:
        return obj
    if isinstance(obj, dict):
        return {(k.item() if isinstance(k, np.generic) else k): to_strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_strict(v) for v in obj]
    if isinstance(obj, (np.ndarray, np.generic)):
        return to_strict(obj.tolist())
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj: Any, *, indent: int | None = 2, sort_keys: bool = False) -> str:
    """Strict JSON text of ``obj`` (see :func:`to_strict`); ``indent=None`` gives one line.

    Raises:
        TypeError: an object JSON cannot hold.
    """
    return json.dumps(to_strict(obj), indent=indent, sort_keys=sort_keys, allow_nan=False)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path (unique name, same folder) to write, renamed onto ``path`` when the block succeeds.

    The folder is created; on an error the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def complete_lines(path: str | os.PathLike[str], *, repair: bool = True) -> list[str]:
    """The newline-terminated lines of an appended-to file (JSON lines), without their newlines.

    A last line without its newline — the writer was stopped while writing it — is dropped; with ``repair`` it
    is also cut from the file (atomically, :func:`atomic_path`), so that the run about to resume appends on a
    fresh line instead of onto the torn one. Readers that do not write (a summary) pass ``repair=False``: the
    file may be another process's, still being appended to.
    """
    path = Path(path)
    lines = path.read_text().splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines.pop()
        if repair:
            with atomic_path(path) as tmp:
                tmp.write_text("".join(lines))
    return [ln[:-1] for ln in lines]


def write_json(obj: Any, path: str | os.PathLike[str], *, indent: int | None = 2, sort_keys: bool = False) -> None:
    """Write ``obj`` as strict JSON (:func:`dumps`) atomically (:func:`atomic_path`)."""
    text = dumps(obj, indent=indent, sort_keys=sort_keys) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text)
