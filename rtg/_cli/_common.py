"""Helpers shared by the subcommand modules: ``--json PATH`` output."""

from __future__ import annotations

import argparse
from typing import Any

from rtg.jsonio import dumps, write_json

__all__ = ["add_json_argument", "emit", "write_json"]


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--json PATH`` (write the result there; it is always printed too)."""
    parser.add_argument("--json", metavar="PATH", default=None, help="write the result as JSON to PATH")


def emit(obj: Any, path: str | None) -> None:
    """Print ``obj`` as JSON and, when ``path`` is given, write it there too."""
    print(dumps(obj))
    if path:
        write_json(obj, path)
