"""JSON output shared by the library and the CLI: strict (NaN and ±inf written as null), NumPy-aware, atomic.

Every JSON file rtg writes goes through :func:`write_json`, every JSON line through :func:`dumps`, so that
strict parsers (jq, JavaScript, ``json.loads(..., parse_constant=...)``) read them. :func:`atomic_path`
is the one temp-file-then-rename helper for other files (checkpoints, CSV).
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

__all__ = ["write_json", "dumps", "to_strict", "atomic_path"]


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


def write_json(obj: Any, path: str | os.PathLike[str], *, indent: int | None = 2, sort_keys: bool = False) -> None:
    """Write ``obj`` as strict JSON (:func:`dumps`) atomically (:func:`atomic_path`)."""
    text = dumps(obj, indent=indent, sort_keys=sort_keys) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text)
