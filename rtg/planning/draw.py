"""The picture of a plan: the target's mask and the grasp drawn on the colour (or false-colour depth) image.

Drawn elements (all in the input image's pixels):

* the supporting table's extent (the convex hull of its inliers, cyan) when the table is known
  (``table=`` or a ``table`` attribute of the result);
* every detection's outline (white), the target's mask tinted green with a green outline;
* the jaw line: a segment through the grasp centre along the image direction (cos θ, sin θ), as long as
  the jaw opening at the grasp depth (``gripper_width · fx / z`` pixels), with a short bar across each end
  for the fingers;
* the centre: a filled dot;
* the approach marker: a circle with a cross (⊗, "into the image"), since the gripper approaches along the
  optical axis;
* a caption with the quality, or the reason when there is no grasp.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rtg.planning.planner import PlanResult

__all__ = ["false_color_depth", "draw_plan", "save_plan_image"]

_GREEN = (40, 220, 60)
_RED = (230, 40, 40)
_YELLOW = (255, 220, 0)
_WHITE = (255, 255, 255)
_CYAN = (0, 220, 255)


def false_color_depth(depth: np.ndarray) -> np.ndarray:
    """A false-colour rendering of a depth image (near = warm, far = cool, missing = black).

    Args:
        depth: (H, W) float metres; NaN / ≤ 0 missing.

    Returns:
        (H, W, 3) uint8 RGB.
    """
    depth = np.asarray(depth, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(depth) & (depth > 0)
    out = np.zeros((*depth.shape, 3), np.uint8)
    if not valid.any():
        return out
    lo, hi = np.percentile(depth[valid], [1, 99])
    if hi <= lo:
        hi = lo + 1e-6
    scaled = np.zeros(depth.shape, np.uint8)
    scaled[valid] = np.clip(255.0 * (hi - depth[valid]) / (hi - lo), 0, 255).astype(np.uint8)
    bgr = cv2.applyColorMap(scaled, cv2.COLORMAP_TURBO)
    out[valid] = bgr[valid][:, ::-1]
    return out


def _outline(img: np.ndarray, mask: np.ndarray, color: tuple[int, int, int], thickness: int) -> None:
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(img, contours, -1, color, thickness, lineType=cv2.LINE_AA)


def draw_plan(result: PlanResult, depth: np.ndarray, color: np.ndarray | None = None, *,
              table: Any = None) -> np.ndarray:
    """Draw a plan.

    Args:
        result: what :func:`rtg.planning.plan` returned for these images.
        depth: (H, W) float metres (the background when ``color`` is None).
        color: (H, W, 3) uint8 RGB or None.
        table: the supporting table (:class:`rtg.detect.TableEstimate`, ``DiscoveryResult.table``) whose
            extent is drawn; None: ``result.table`` when the result has one, else no table.

    Returns:
        (H, W, 3) uint8 RGB picture (see the module docstring for what is drawn).
    """
    img = (np.array(color, dtype=np.uint8, copy=True) if color is not None else false_color_depth(depth))
    img = np.ascontiguousarray(img[..., :3])
    H, W = img.shape[:2]
    thick = max(1, int(round(min(H, W) / 240)))
    table = table if table is not None else getattr(result, "table", None)
    hull = getattr(table, "hull_px", None)
    if hull is not None and len(hull) >= 3:
        cv2.polylines(img, [np.asarray(hull, np.int32).reshape(-1, 1, 2)], True, _CYAN, thick, cv2.LINE_AA)
    for d in result.detections:
        _outline(img, d.mask, _WHITE, thick)
    if result.detection is not None:
        m = result.detection.mask.astype(bool)
        tint = np.array(_GREEN, np.float64)
        img[m] = (0.55 * img[m] + 0.45 * tint).astype(np.uint8)
        _outline(img, m, _GREEN, thick)
    if result.grasp is not None and result.jaw_width_px is not None:
        g = result.grasp
        c = np.array([g.u, g.v])
        d = np.array([np.cos(g.theta), np.sin(g.theta)])
        n = np.array([-d[1], d[0]])
        half = 0.5 * result.jaw_width_px
        a, b = c - half * d, c + half * d
        finger = max(3.0, 0.15 * result.jaw_width_px)

        def pt(x: np.ndarray) -> tuple[int, int]:
            return int(round(x[0])), int(round(x[1]))

        cv2.line(img, pt(a), pt(b), _RED, thick + 1, lineType=cv2.LINE_AA)
        for e in (a, b):
            cv2.line(img, pt(e - finger * n), pt(e + finger * n), _RED, thick + 1, lineType=cv2.LINE_AA)
        r = max(4, int(round(0.12 * result.jaw_width_px)))
        cv2.circle(img, pt(c), r, _YELLOW, thick, lineType=cv2.LINE_AA)
        k = r / np.sqrt(2.0)
        cv2.line(img, pt(c + [-k, -k]), pt(c + [k, k]), _YELLOW, thick, lineType=cv2.LINE_AA)
        cv2.line(img, pt(c + [-k, k]), pt(c + [k, -k]), _YELLOW, thick, lineType=cv2.LINE_AA)
        cv2.circle(img, pt(c), max(2, thick + 1), _RED, -1, lineType=cv2.LINE_AA)
        caption = f"grasp quality {result.quality:.3f}  z {g.z:.3f} m  theta {np.degrees(g.theta):.0f} deg"
    else:
        caption = result.reason or "no grasp"
    scale = max(0.35, min(H, W) / 960)
    cv2.putText(img, caption[:110], (6, int(18 * scale / 0.5)), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0),
                thick + 2, cv2.LINE_AA)
    cv2.putText(img, caption[:110], (6, int(18 * scale / 0.5)), cv2.FONT_HERSHEY_SIMPLEX, scale, _WHITE, thick,
                cv2.LINE_AA)
    return img


def save_plan_image(path: str | os.PathLike[str], result: PlanResult, depth: np.ndarray,
                    color: np.ndarray | None = None, *, table: Any = None) -> Path:
    """Draw a plan (:func:`draw_plan`, ``table`` as there) and write it as PNG atomically (temp file in the
    same folder, then rename).

    Returns:
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    img = draw_plan(result, depth, color, table=table)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".png")
    os.close(fd)
    try:
        if not cv2.imwrite(tmp, img[..., ::-1]):
            raise OSError(f"cannot write {path}")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
