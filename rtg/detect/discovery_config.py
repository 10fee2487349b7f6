"""The settings of object discovery (:class:`rtg.detect.GrabCutDiscovery`), validated on construction."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from rtg.errors import ConfigError

__all__ = ["DiscoveryConfig"]


@dataclass(frozen=True)
class DiscoveryConfig:
    """Settings of :class:`GrabCutDiscovery`.

    Attributes:
        seed: seed of the generator used when ``discover`` gets ``rng=None``.
        max_depth_m: depths at or beyond this are treated as holes, metres.
        plane_threshold_m: RANSAC / refit inlier distance to the table plane, metres.
        ransac_iterations: plane hypotheses.
        ransac_samples: at most this many valid points take part in the plane fit.
        min_height_m: a pixel belongs to the seed mask above this height over the table, metres, ...
        height_noise_factor: ... or above this many times the RMS residual of the table plane fit, whichever
            is larger (noisy sensors get a higher threshold automatically).
        max_height_m: ... and below this height (drops the robot arm reaching in from above), metres.
        min_area_px: regions (and final masks) smaller than this many pixels are dropped.
        open_radius_px: radius of the morphological opening of the seed mask, pixels (0 = none).
        hole_bridge_px: depth holes that a closing of this radius (pixels) fills join the seed mask, so that
            a band without depth does not cut an object in two (0 = off).
        depth_jump: ``(absolute, relative)``: an occluding contour is a depth step larger than
            ``max(absolute, relative * z)`` between 4-neighbours (metres, and metres per metre of depth).
        split_by_color: split regions holding two distinct hues (needs rgb).
        color_split_distance: minimum distance between the two k-means centres in the chromaticity plane
            (unit hue vector × min(chroma, 40), CIE-Lab units) for a colour split.
        color_min_fraction: each colour part must hold at least this fraction of the region's pixels.
        max_color_splits: recursion depth of colour splitting (2**depth parts at most per region).
        min_fragment_fraction: a fragment smaller than this fraction of its connected component is merged
            back into its neighbour rather than kept as an object.
        refine: run GrabCut; False returns the depth seed regions (the baseline GrabCut is measured against).
        grabcut_iterations: ``cv2.grabCut`` iterations.
        margin_px: ROI margin around the region's bounding box, pixels (at least), ...
        margin_frac: ... or this fraction of the box's larger side, whichever is larger.
        ring_px: width of the probable-background ring around the region, pixels; beyond it is sure
            background.
        core_erode_px: the sure-foreground core is the region eroded by this many pixels.
        table_background_m: ring pixels with valid depth lower than this above the table and at least
            ``table_background_gap_px`` from the region are sure background (None: leave them probable).
        table_background_gap_px: see ``table_background_m``.
        grabcut_max_side: the ROI is downsampled so that its larger side is at most this many pixels.
        normal_image_height_m: height that maps to 255 in the depth-only GrabCut image (the channel is
            255 · sqrt(h / normal_image_height_m)), metres.
        max_planes: plane candidates extracted by sequential RANSAC when looking for the supporting table
            (:mod:`rtg.detect.table`).
        depth_noise_rel: depth noise of the sensor per square metre of depth, σ(z) = depth_noise_rel · z²
            (metres); inlier distances grow as ``max(plane_threshold_m, 3 σ(z))`` and the height threshold as
            ``height_noise_factor`` times the table's own noise scaled with z².
        normal_tolerance_deg: a table inlier's surface normal lies within this angle of the plane's, degrees.
        min_table_area_m2: a supporting table shows at least this much visible top, square metres, ...
        min_table_fraction: ... or covers this fraction of the valid pixels (close-up views).
        parallel_tolerance_deg: two planes within this angle are parallel (a table over the floor), degrees.
        rest_tolerance_m: a region touching the image border must have points this close to the table plane
            (plus the depth noise) next to the table's pixels to count as resting on it, metres.
        hover_fraction: a region hovers above the table (a robot's fingers) when this fraction of its points
            have their foot on visible table away from it; hovering regions are not objects (1 = off).
        extent_margin_m: the table's extent is grown by this much (at the table's median depth) before the
            footprint test, metres: objects at its far edge hide the table top behind them.
        fragment_radius_m: a depth part under a quarter of the size of the part it touches merges into it
            when no pixel of it lies farther than this from its edge (a strip along an occluding contour), and
            a small colour part lying within this of the region's outline is no object of its own, metres
            (converted to pixels at the table's median depth).
        base_view_angle_deg: when the camera sees the table at more than this angle from its normal, the
            bases of the objects facing it are visible: a colour split of a region that shows its base is kept
            only if every small part (under 40 % of the region) shows a base of its own (a label band or a lid
            is not an object), degrees.
        flying_pixel_filter: drop pixels whose depth lies between a nearer and a farther 3×3 neighbour by
            more than the depth-step threshold each way (flying pixels at occluding contours).
        workspace_px: optional (u, v) polygon, pixels: only objects whose centroid lies inside are kept.
        workspace_box_m: optional (x_min, y_min, x_max, y_max) box in the table frame
            (:func:`rtg.detect.table.table_frame`), metres: only objects whose foot centroid lies inside are kept.
    """

    seed: int = 0
    max_depth_m: float = 5.0
    plane_threshold_m: float = 0.005
    ransac_iterations: int = 128
    ransac_samples: int = 4000
    min_height_m: float = 0.004
    height_noise_factor: float = 4.0
    max_height_m: float = 0.35
    min_area_px: int = 60
    open_radius_px: int = 1
    hole_bridge_px: int = 4
    depth_jump: tuple[float, float] = (0.015, 0.02)
    split_by_color: bool = True
    color_split_distance: float = 20.0
    color_min_fraction: float = 0.04
    max_color_splits: int = 3
    min_fragment_fraction: float = 0.08
    refine: bool = True
    grabcut_iterations: int = 4
    margin_px: int = 10
    margin_frac: float = 0.25
    ring_px: int = 8
    core_erode_px: int = 3
    table_background_m: float | None = 0.002
    table_background_gap_px: int = 3
    grabcut_max_side: int = 160
    normal_image_height_m: float = 0.15
    max_planes: int = 6
    depth_noise_rel: float = 0.0025
    normal_tolerance_deg: float = 30.0
    min_table_area_m2: float = 0.04
    min_table_fraction: float = 0.2
    parallel_tolerance_deg: float = 10.0
    rest_tolerance_m: float = 0.025
    hover_fraction: float = 0.3
    extent_margin_m: float = 0.05
    fragment_radius_m: float = 0.007
    base_view_angle_deg: float = 30.0
    flying_pixel_filter: bool = True
    workspace_px: tuple[tuple[float, float], ...] | None = None
    workspace_box_m: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        positive = (
            "max_depth_m",
            "plane_threshold_m",
            "min_height_m",
            "color_split_distance",
            "normal_image_height_m",
            "height_noise_factor",
        )
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v > 0):
                raise ConfigError(f"DiscoveryConfig.{name}: expected a finite number > 0, found {v!r}")
        ints_min = {
            "ransac_iterations": 1,
            "ransac_samples": 50,
            "min_area_px": 1,
            "open_radius_px": 0,
            "hole_bridge_px": 0,
            "max_color_splits": 0,
            "grabcut_iterations": 1,
            "margin_px": 1,
            "ring_px": 1,
            "core_erode_px": 0,
            "table_background_gap_px": 0,
            "grabcut_max_side": 16,
            "seed": 0,
            "max_planes": 1,
        }
        for name, lo in ints_min.items():
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < lo:
                raise ConfigError(f"DiscoveryConfig.{name}: expected an int >= {lo}, found {v!r}")
        if not self.max_height_m > self.min_height_m:
            raise ConfigError(
                f"DiscoveryConfig.max_height_m: expected > min_height_m={self.min_height_m}, found {self.max_height_m}"
            )
        jump = self.depth_jump
        if not (isinstance(jump, tuple) and len(jump) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in jump)
                and jump[0] > 0 and 0 <= jump[1] <= 1):
            raise ConfigError(
                f"DiscoveryConfig.depth_jump: expected (absolute > 0 m, relative in [0, 1]), found {jump!r}")
        for name in ("margin_frac",):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and 0 <= v <= 1):
                raise ConfigError(f"DiscoveryConfig.{name}: expected a number in [0, 1], found {v!r}")
        for name in ("color_min_fraction", "min_fragment_fraction"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0 <= v < 0.5):
                raise ConfigError(f"DiscoveryConfig.{name}: expected a number in [0, 0.5), found {v!r}")
        tb = self.table_background_m
        if tb is not None and not (isinstance(tb, (int, float)) and 0 < tb <= self.min_height_m):
            raise ConfigError(
                f"DiscoveryConfig.table_background_m: expected None or in (0, min_height_m={self.min_height_m}], "
                f"found {tb!r}"
            )
        for name in ("split_by_color", "refine", "flying_pixel_filter"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"DiscoveryConfig.{name}: expected a bool, found {getattr(self, name)!r}")
        for name in ("min_table_area_m2", "rest_tolerance_m", "fragment_radius_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v > 0):
                raise ConfigError(f"DiscoveryConfig.{name}: expected a finite number > 0, found {v!r}")
        for name in ("depth_noise_rel", "extent_margin_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v >= 0):
                raise ConfigError(f"DiscoveryConfig.{name}: expected a finite number >= 0, found {v!r}")
        for name in ("min_table_fraction", "hover_fraction"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v <= 1):
                raise ConfigError(f"DiscoveryConfig.{name}: expected a number in (0, 1], found {v!r}")
        for name in ("normal_tolerance_deg", "parallel_tolerance_deg", "base_view_angle_deg"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 90):
                raise ConfigError(f"DiscoveryConfig.{name}: expected degrees in [0, 90], found {v!r}")
        if self.workspace_px is not None:
            try:
                poly = np.asarray(self.workspace_px, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"DiscoveryConfig.workspace_px: expected (u, v) points, found {self.workspace_px!r}"
                                  ) from exc
            if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
                raise ConfigError(f"DiscoveryConfig.workspace_px: expected at least 3 finite (u, v) points, "
                                  f"found {self.workspace_px!r}")
        if self.workspace_box_m is not None:
            try:
                box = np.asarray(self.workspace_box_m, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"DiscoveryConfig.workspace_box_m: expected (x_min, y_min, x_max, y_max), "
                                  f"found {self.workspace_box_m!r}") from exc
            if box.shape != (4,) or not np.all(np.isfinite(box)) or box[0] >= box[2] or box[1] >= box[3]:
                raise ConfigError(f"DiscoveryConfig.workspace_box_m: expected finite (x_min, y_min, x_max, y_max) "
                                  f"with min < max, found {self.workspace_box_m!r}")

    def replace(self, **changes: object) -> DiscoveryConfig:
        """A copy with some fields changed (validated again)."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return DiscoveryConfig(**kw)  # type: ignore[arg-type]
