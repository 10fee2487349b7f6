"""Result type of object discovery."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Detection"]


@dataclass(frozen=True, eq=False)
class Detection:
    """One object found on the table.

    Attributes:
        mask: (H, W) bool, the object's pixels.
        bbox: (x0, y0, x1, y1) int pixel box, columns x and rows y; x0, y0 inclusive, x1, y1 exclusive.
        score: confidence in [0, 1]: agreement (IoU) between the depth seed and the refined mask, times the
            fraction of the mask with valid depth. 1 for a depth-only (unrefined) detection with full depth.
        centroid_px: (u, v) float mean pixel column and row of the mask.
        centroid_cam: (3,) float64, metres, camera frame (OpenCV): median 3-D point of the mask's valid pixels.
        mean_rgb: (3,) float64 in [0, 1], robust mean colour of the mask's interior; None without an rgb image.
        color: colour name of ``mean_rgb`` (:func:`rtg.colors.color_name`); None without an rgb image.
        area_px: number of mask pixels.
        area_m2: visible area in square metres, each pixel counted as (z / fx) · (z / fy) at its depth.
        size_m: (3,) float64 metres: (major, minor) horizontal extent on the table plane and the height.
        height_m: height of the object's top above the table plane (98th percentile), metres.
        label: index of this detection in the list ``discover`` returned.
    """

    mask: np.ndarray
    bbox: tuple[int, int, int, int]
    score: float
    centroid_px: tuple[float, float]
    centroid_cam: np.ndarray
    mean_rgb: np.ndarray | None
    color: str | None
    area_px: int
    area_m2: float
    size_m: np.ndarray
    height_m: float
    label: int = 0

    def __repr__(self) -> str:
        u, v = self.centroid_px
        return (
            f"Detection(label={self.label}, color={self.color!r}, bbox={self.bbox}, area_px={self.area_px}, "
            f"centroid_px=({u:.1f}, {v:.1f}), size_m={np.round(self.size_m, 3).tolist()}, score={self.score:.2f})"
        )
