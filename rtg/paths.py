"""Where rtg finds its shipped data (``data/`` at the repository root).

``RTG_DATA`` overrides the location (for an installed wheel that was built without the data folder, or a
user's own copy). Nothing is ever downloaded.
"""

from __future__ import annotations

import os
from pathlib import Path

from rtg.errors import AssetError

__all__ = ["data_dir", "data_path"]


def data_dir() -> Path:
    """The shipped data folder: ``$RTG_DATA`` if set, else ``<repo>/data``."""
    env = os.environ.get("RTG_DATA")
    root = Path(env) if env else Path(__file__).resolve().parents[1] / "data"
    return root


def data_path(*parts: str, must_exist: bool = True) -> Path:
    """A path inside the data folder, e.g. ``data_path("models", "gqcnn-cpu.pt")``.

    Raises:
        AssetError: ``must_exist`` and the file is not there (names the path and how to make it).
    """
    p = data_dir().joinpath(*parts)
    if must_exist and not p.exists():
        raise AssetError(f"shipped asset {p} is missing (expected under {data_dir()}; set RTG_DATA to override)")
    return p
