"""Camera-intrinsics files in every format :func:`rtg.planning.load_intrinsics` reads, for the planning tests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["write_intrinsics_files"]


def write_intrinsics_files(K: np.ndarray, W: int, H: int, folder: Path) -> dict[str, str]:
    """Write ``K`` as a 3 x 3 JSON list, a JSON dict with the image size and an autolab ``.intr`` file.

    Args:
        K: (3, 3) intrinsics, pixels.
        W, H: image width and height written into the dict and ``.intr`` files, pixels.
        folder: existing folder the files are written to (``K.json``, ``Kd.json``, ``cam.intr``).

    Returns:
        The intrinsics argument of each format by name: ``list``, ``dict``, ``intr`` (paths) and ``string``
        (``"fx,fy,cx,cy"``).
    """
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    (folder / "K.json").write_text(json.dumps(K.tolist()))
    (folder / "Kd.json").write_text(json.dumps({"K": K.tolist(), "width": W, "height": H}))
    (folder / "cam.intr").write_text(json.dumps({"_frame": "camera", "_fx": fx, "_fy": fy, "_cx": cx, "_cy": cy,
                                                 "_skew": 0.0, "_height": H, "_width": W, "_K": 0}))
    return {"list": str(folder / "K.json"), "dict": str(folder / "Kd.json"), "intr": str(folder / "cam.intr"),
            "string": f"{fx},{fy},{cx},{cy}"}
