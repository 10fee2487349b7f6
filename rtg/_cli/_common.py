"""Helpers shared by the subcommand modules: ``--json PATH`` output and atomic file writes."""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["add_json_argument", "emit", "write_json"]


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--json PATH`` (write the result there; it is always printed too)."""
    parser.add_argument("--json", metavar="PATH", default=None, help="write the result as JSON to PATH")


def _default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json(obj: Any, path: str | os.PathLike) -> None:
    """Write ``obj`` as indented JSON atomically (temp file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(obj, f, indent=2, default=_default)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def emit(obj: Any, path: str | None) -> None:
    """Print ``obj`` as JSON and, when ``path`` is given, write it there too."""
    print(json.dumps(obj, indent=2, default=_default))
    if path:
        write_json(obj, path)
