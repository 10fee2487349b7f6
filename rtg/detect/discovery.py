"""Depth-seeded GrabCut object discovery on the supporting table.

The pipeline for one RGB-D frame (all steps in the camera frame, OpenCV axes, metres):

1. drop holes (NaN, inf, 0, beyond ``max_depth_m``) and flying pixels (a depth between a nearer and a farther
   neighbour, as sensors give at occluding contours); back-project the depth image with K;
2. find the *supporting table* (:func:`rtg.detect.table.find_supporting_table`): several plane candidates by
   sequential RANSAC with depth-dependent inlier distances, the one that the objects stand on chosen (not the
   floor under it, a wall or a box top), its extent the convex hull of its inliers; no table is an answer with
   a reason (``DiscoveryResult.reason``), not an exception;
3. the *seed mask*: valid pixels higher than ``min_height_m`` (or the table's noise, growing with z²) above
   the plane and below ``max_height_m``, cleaned by a morphological opening;
4. candidate regions: connected components of the seed mask after cutting it along depth discontinuities
   (the far side of every occluding contour), a part enclosed by and behind another (a cup's inside) and
   slivers along contours merged back; then split further by colour where one region holds two clearly
   different hues (k-means with two clusters on shading-invariant chromaticity; on oblique views every colour
   part must show a base of its own); small fragments are merged back into their neighbours;
5. only regions that stand on the table are kept: their footprint (points projected along the normal)
   inside the table's extent, resting on it when they enter from the image border, not hovering above
   visible table (a robot's fingers), inside the optional workspace;
6. per region, a GrabCut trimap on a cropped ROI: sure foreground = the region's core (eroded),
   probable foreground = the region, probable background = a ring around it, sure background = the rest
   (other regions and, by default, table pixels a little away from the region); ``cv2.grabCut`` refines it
   on the ROI (downsampled when the ROI is large), seeded through ``cv2.setRNGSeed`` from the caller's
   generator;
7. pixels claimed by two refined masks go to the nearer seed region; each mask becomes a :class:`Detection`.

Without a colour image (``rgb=None``) GrabCut runs on an image built from the surface normals and the
height above the table, and colour splitting is skipped.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import cv2
import numpy as np
from scipy import ndimage

from rtg.camera import backproject_image, check_depth, check_intrinsics, valid_mask
from rtg.colors import dominant_color_name
from rtg.detect.geometry import Plane, check_rgb, surface_normals
from rtg.detect.table import (
    TableEstimate,
    find_supporting_table,
    foot_pixels,
    hovering_regions,
    inside_mask,
    resting_regions,
)
from rtg.detect.types import Detection
from rtg.errors import ConfigError, DetectionError
from rtg.rng import as_generator

__all__ = ["DiscoveryConfig", "GrabCutDiscovery", "DiscoveryResult"]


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
        depth_jump_m: an occluding contour is a depth step larger than
            ``max(depth_jump_m, depth_jump_rel * z)`` between 4-neighbours, metres.
        depth_jump_rel: relative part of the step threshold (per metre of depth).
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
    depth_jump_m: float = 0.015
    depth_jump_rel: float = 0.02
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
            "depth_jump_m",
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
        for name in ("depth_jump_rel", "margin_frac"):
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


@dataclass(frozen=True, eq=False)
class DiscoveryResult:
    """Everything :meth:`GrabCutDiscovery.run` computed for one frame.

    Attributes:
        detections: the objects, sorted left to right by pixel centroid column.
        plane: the supporting table's plane (None when no table was found).
        seed_labels: (H, W) int32, candidate region of each pixel before GrabCut (0 = none, 1..R), the
            regions kept as objects on the table.
        height: (H, W) float32, metres above the table plane, NaN at holes (all NaN without a table).
        table: the supporting table (plane, inlier mask, extent, hull); None when none was found.
        reason: why there is no detection ("no table found: ...", "no object on the table: ..."); None when
            there are detections.
        rejected: number of candidate regions above the table plane that were not objects on the table
            (footprint off the table, entering from the border without resting on it, hovering, outside the
            workspace).
    """

    detections: list[Detection]
    plane: Plane | None
    seed_labels: np.ndarray
    height: np.ndarray
    table: TableEstimate | None = None
    reason: str | None = None
    rejected: int = 0


_STACKED_PART_FRACTION = 0.4  # see GrabCutDiscovery._split_color


def _disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def _bbox(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1) of the mask's pixels (x1, y1 exclusive); None for an empty mask."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0 or len(cols) == 0:
        return None
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def _flying_pixels(depth: np.ndarray, valid: np.ndarray, jump_m: float, jump_rel: float) -> np.ndarray:
    """(H, W) bool: valid pixels with both a nearer and a farther 3×3 neighbour beyond the step threshold.

    Such a pixel lies between two surfaces (a *flying pixel* at an occluding contour, where the sensor mixes
    foreground and background); a true contour pixel has a big step on one side only.
    """
    z = np.where(valid, depth, np.float32(np.nan)).astype(np.float32)
    k = np.ones((3, 3), np.uint8)
    zmin = cv2.erode(np.where(valid, z, np.float32(np.inf)), k, borderType=cv2.BORDER_REPLICATE)
    zmax = cv2.dilate(np.where(valid, z, np.float32(-np.inf)), k, borderType=cv2.BORDER_REPLICATE)
    thr = np.maximum(jump_m, jump_rel * np.nan_to_num(z, nan=0.0))
    with np.errstate(invalid="ignore"):
        return valid & (z - zmin > thr) & (zmax - z > thr)


def _fill_nearest(labels: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Give every unlabelled pixel of ``region`` the label of the nearest labelled pixel."""
    known = labels > 0
    if not known.any():
        return labels
    todo = region & ~known
    if not todo.any():
        return labels
    _, (ri, ci) = ndimage.distance_transform_edt(~known, return_indices=True)
    out = labels.copy()
    out[todo] = labels[ri[todo], ci[todo]]
    return out


def _merge_small(labels: np.ndarray, region: np.ndarray, min_px: int) -> np.ndarray:
    """Relabel fragments smaller than ``min_px`` to their nearest larger neighbour; labels renumbered 1..n."""
    ids, counts = np.unique(labels[labels > 0], return_counts=True)
    keep = ids[counts >= min_px]
    if len(keep) == 0:
        keep = ids[np.argmax(counts) : np.argmax(counts) + 1]
    out = np.zeros_like(labels)
    for new, i in enumerate(keep, start=1):
        out[labels == i] = new
    return _fill_nearest(out, region)


def _view_angle_deg(table: TableEstimate, K: np.ndarray) -> float:
    """Angle between the table's normal and the ray to the centre of its visible top, degrees."""
    vs, us = np.nonzero(table.mask)
    if len(us) == 0:
        return 0.0
    ray = np.array([(us.mean() - K[0, 2]) / K[0, 0], (vs.mean() - K[1, 2]) / K[1, 1], 1.0])
    c = abs(float(ray @ table.plane.normal)) / float(np.linalg.norm(ray))
    return float(np.degrees(np.arccos(min(1.0, c))))


def _merge_enclosed(parts: list[np.ndarray], depth: np.ndarray | None = None) -> list[np.ndarray]:
    """Merge every part that another part encloses in the image and that lies behind it (a cup's inside,
    cut off by its rim); ``depth``: (h, w) float metres of the same crop (None: no depth condition)."""
    if len(parts) < 2:
        return parts
    parts = sorted(parts, key=lambda p: -int(p.sum()))

    def zmed(m: np.ndarray) -> float:
        if depth is None:
            return 0.0
        z = depth[m]
        z = z[np.isfinite(z)]
        return float(np.median(z)) if len(z) else float("nan")

    out: list[np.ndarray] = []
    for p in parts:
        for q in out:
            closed = cv2.morphologyEx(q.astype(np.uint8), cv2.MORPH_CLOSE, _disk(2)).astype(bool)
            if not (p & ~ndimage.binary_fill_holes(closed)).any() and not zmed(p) < zmed(q):
                q |= p
                break
        else:
            out.append(p.copy())
    return out


def _chroma_features(lab: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 Lab (OpenCV scale) -> (N, 2) float: unit hue vector × min(chroma, 40)."""
    ab = lab[:, 1:3].astype(np.float64) - 128.0
    c = np.linalg.norm(ab, axis=1, keepdims=True)
    return ab / np.maximum(c, 1e-6) * np.minimum(c, 40.0)


def _two_means(x: np.ndarray, iterations: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic 2-means on (N, d) features.

    Initialisation: the median, and the point at the 98th percentile of distance from it (robust to a few
    outlying pixels). Returns (labels (N,) int64 in {0, 1}, centres (2, d)).
    """
    c0 = np.median(x, axis=0)
    d0 = np.linalg.norm(x - c0, axis=1)
    c1 = x[np.argsort(d0)[min(len(x) - 1, int(0.98 * len(x)))]]
    centres = np.stack([c0, c1]).astype(np.float64)
    lab = np.full(len(x), -1, dtype=np.int64)
    for _ in range(iterations):
        d = np.linalg.norm(x[:, None, :] - centres[None], axis=2)
        new = np.argmin(d, axis=1)
        if np.array_equal(new, lab):
            break
        lab = new
        for k in range(2):
            if np.any(lab == k):
                centres[k] = x[lab == k].mean(axis=0)
    return lab, centres


class GrabCutDiscovery:
    """Finds every object standing on a table in one RGB-D (or depth-only) frame.

    Args:
        config: the settings; the default suits a 640×480 camera 0.6–0.8 m above the table.
    """

    def __init__(self, config: DiscoveryConfig | None = None) -> None:
        self.config = config if config is not None else DiscoveryConfig()
        if not isinstance(self.config, DiscoveryConfig):
            raise ConfigError(f"GrabCutDiscovery: expected a DiscoveryConfig, found {type(self.config).__name__}")

    # ------------------------------------------------------------------ public
    def discover(
        self,
        rgb: np.ndarray | None,
        depth: np.ndarray,
        K: np.ndarray,
        *,
        rng: np.random.Generator | int | None = None,
    ) -> list[Detection]:
        """Detect the objects on the table.

        Args:
            rgb: (H, W, 3) uint8 colour image registered with ``depth``, or None for a depth-only camera.
            depth: (H, W) float32, metres along the optical axis; NaN, inf or 0 mark holes.
            K: (3, 3) pinhole intrinsics, pixels.
            rng: generator (or int seed) for the plane fit and GrabCut; None uses ``config.seed``.
                Same input and same generator state give identical masks.

        Returns:
            One :class:`Detection` per object, sorted left to right by pixel centroid; [] for an empty table.

        Raises:
            InputError: wrong type, shape or dtype of an input.
            DetectionError: no supporting table was found (too few valid depth pixels, no plane large enough);
                its message is :attr:`DiscoveryResult.reason`. An empty table gives ``[]``.
        """
        result = self.run(rgb, depth, K, rng=rng)
        if result.table is None:
            raise DetectionError(result.reason or "no table found")
        return result.detections

    def run(
        self,
        rgb: np.ndarray | None,
        depth: np.ndarray,
        K: np.ndarray,
        *,
        rng: np.random.Generator | int | None = None,
    ) -> DiscoveryResult:
        """Like :meth:`discover`, but returns the table, the seed regions, the height map and the reason.

        Never raises for the image's content: without a table, ``table`` is None and ``reason`` says why.

        Raises:
            InputError: wrong type, shape or dtype of an input.
        """
        depth = check_depth(depth)
        rgb = check_rgb(rgb, depth.shape)
        K = check_intrinsics(K)
        gen = as_generator(rng, default_seed=self.config.seed)
        return self._run(rgb, depth, K, gen)

    # ------------------------------------------------------------------ steps
    def _run(
        self, rgb: np.ndarray | None, depth: np.ndarray, K: np.ndarray, rng: np.random.Generator
    ) -> DiscoveryResult:
        cfg = self.config
        H, W = depth.shape
        valid = valid_mask(depth, cfg.max_depth_m)
        n_valid = int(valid.sum())
        no_labels = np.zeros((H, W), dtype=np.int32)
        if n_valid < 50:
            return DiscoveryResult([], None, no_labels, np.full((H, W), np.nan, np.float32), reason=(
                f"no table found: only {n_valid} of {depth.size} pixels have a valid depth (finite, > 0, "
                f"< {cfg.max_depth_m} m)"))
        flying = None
        if cfg.flying_pixel_filter:
            flying = _flying_pixels(depth, valid, cfg.depth_jump_m, cfg.depth_jump_rel)
            valid &= ~flying
        depth = np.where(valid, depth, np.float32(np.nan))
        points = backproject_image(depth, K)
        table, why = find_supporting_table(points, valid, K, cfg, rng)
        if table is None:
            return DiscoveryResult([], None, no_labels, np.full((H, W), np.nan, np.float32), reason=why)
        plane = table.plane
        height = plane.height(points).astype(np.float32)
        z = np.nan_to_num(depth, nan=0.0)
        zt = z[table.mask].astype(np.float64)
        rt = height[table.mask].astype(np.float64)
        sigma0 = float(np.sqrt(np.mean(rt**2 / np.maximum(zt, 1e-3) ** 4))) if len(zt) else 0.0
        min_h = np.maximum(cfg.min_height_m, cfg.height_noise_factor * sigma0 * z * z)
        with np.errstate(invalid="ignore"):
            seed = valid & (height > min_h) & (height < cfg.max_height_m)
        if cfg.hole_bridge_px > 0:  # holes (no depth) inside or at the edge of a region join it
            closed = cv2.morphologyEx(seed.astype(np.uint8), cv2.MORPH_CLOSE, _disk(cfg.hole_bridge_px)).astype(bool)
            seed |= closed & ~valid
        if cfg.open_radius_px > 0:
            seed = cv2.morphologyEx(seed.astype(np.uint8), cv2.MORPH_OPEN, _disk(cfg.open_radius_px)).astype(bool)
        lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB) if (rgb is not None and cfg.split_by_color) else None
        zt_med = float(np.median(zt)) if len(zt) else 1.0
        frag_px = max(1.0, cfg.fragment_radius_m * float(K[0, 0]) / max(zt_med, 1e-3))
        grounded = None
        if _view_angle_deg(table, K) > cfg.base_view_angle_deg:
            with np.errstate(invalid="ignore"):
                grounded = seed & (height < cfg.rest_tolerance_m + np.maximum(cfg.plane_threshold_m, 3 * sigma0 * z**2))
        labels = self._regions(seed, depth, lab, grounded, frag_px, flying)
        labels, rejected = self._on_table(labels, table, points, height, depth, K)
        n_regions = int(labels.max())
        if n_regions == 0:
            why = "no object on the table" + (
                f": {rejected} region(s) above its plane are off the table, hovering or outside the workspace"
                if rejected else "")
            return DiscoveryResult([], plane, labels, height, table=table, reason=why, rejected=rejected)
        if cfg.refine:
            if rgb is not None:
                image = rgb
            else:  # holes take the depth of the nearest valid pixel, so they look like their surroundings
                filled = points
                if not valid.all():
                    _, (ri, ci) = ndimage.distance_transform_edt(~valid, return_indices=True)
                    filled = backproject_image(depth[ri, ci], K)
                image = self._geometry_image(filled, plane.height(filled).astype(np.float32))
            masks, scores = self._refine_all(image, labels, height, valid, rng)
        else:
            masks = [labels == i for i in range(1, n_regions + 1)]
            scores = [1.0] * n_regions
        dets = []
        for m, s in zip(masks, scores):
            if int(m.sum()) < cfg.min_area_px:
                continue
            dets.append(self._describe(m, s, rgb, points, height, valid, K, plane))
        dets.sort(key=lambda d: (d.centroid_px[0], d.centroid_px[1]))
        dets = [_relabel(d, i) for i, d in enumerate(dets)]
        why = None if dets else "no object on the table: every region was smaller than min_area_px after GrabCut"
        return DiscoveryResult(dets, plane, labels, height, table=table, reason=why, rejected=rejected)

    def _on_table(
        self,
        labels: np.ndarray,
        table: TableEstimate,
        points: np.ndarray,
        height: np.ndarray,
        depth: np.ndarray,
        K: np.ndarray,
    ) -> tuple[np.ndarray, int]:
        """Keep the regions that stand on the table; (labels renumbered 1..n, number dropped).

        A region is kept when at least half of its feet (points projected along the normal onto the plane)
        fall inside the table's extent grown by ``extent_margin_m``, when it rests on the table if it
        touches the image border, when it does not hover above visible table, when it does not go on above
        ``max_height_m`` (:meth:`_continues_above`), and when it lies in the workspace (if one is set).
        """
        cfg = self.config
        R = int(labels.max())
        if R == 0:
            return labels, 0
        H, W = labels.shape
        plane = table.plane
        zt = float(np.median(depth[table.mask])) if table.mask.any() else 1.0
        margin = int(np.ceil(cfg.extent_margin_m * float(K[0, 0]) / max(zt, 1e-3)))
        extent = table.extent
        if margin > 0:
            extent = cv2.distanceTransform((~extent).astype(np.uint8), cv2.DIST_L2, 3) <= margin
        if cfg.workspace_px is not None:
            ws = np.zeros((H, W), np.uint8)
            cv2.fillPoly(ws, [np.round(np.asarray(cfg.workspace_px, np.float64)).astype(np.int32).reshape(-1, 1, 2)], 1)
            ws = ws.astype(bool)
        rests = resting_regions(labels, height, table.mask, depth, cfg)
        hovers = (hovering_regions(labels, points, height, table.mask, plane, K, cfg, fraction=cfg.hover_fraction)
                  if cfg.hover_fraction < 1 else np.zeros(R + 1, dtype=bool))
        keep = np.zeros(R + 1, dtype=bool)
        for i, sl in enumerate(ndimage.find_objects(labels), start=1):
            if sl is None:
                continue
            reg = labels[sl] == i
            pv = points[sl][reg]
            pv = pv[np.isfinite(pv).all(axis=1)]
            if len(pv) == 0:
                continue
            if len(pv) > 2000:
                pv = pv[np.linspace(0, len(pv) - 1, 2000).astype(np.int64)]
            uv = foot_pixels(pv, plane.normal, plane.offset, K)
            if np.mean(inside_mask(uv, extent)) < 0.5:
                continue
            touches = sl[0].start == 0 or sl[1].start == 0 or sl[0].stop == H or sl[1].stop == W
            if touches and not rests[i]:
                continue
            if hovers[i]:
                continue
            if self._continues_above(labels, i, sl, height, depth):
                continue
            if cfg.workspace_px is not None:
                vs, us = np.nonzero(reg)
                cu, cv = int(round(us.mean())) + sl[1].start, int(round(vs.mean())) + sl[0].start
                if not ws[min(cv, H - 1), min(cu, W - 1)]:
                    continue
            if cfg.workspace_box_m is not None:
                T = table.frame
                f = pv - (pv @ plane.normal + plane.offset)[:, None] * plane.normal[None, :]
                c = f.mean(axis=0) - T[:3, 3]
                x, y = float(c @ T[:3, 0]), float(c @ T[:3, 1])
                x0, y0, x1, y1 = cfg.workspace_box_m
                if not (x0 <= x <= x1 and y0 <= y <= y1):
                    continue
            keep[i] = True
        new = np.zeros(R + 1, dtype=np.int32)
        new[keep] = np.arange(1, int(keep.sum()) + 1, dtype=np.int32)
        return new[labels], int(R - keep.sum())

    def _continues_above(self, labels: np.ndarray, i: int, sl: tuple[slice, slice], height: np.ndarray,
                         depth: np.ndarray) -> bool:
        """Whether region ``i`` is the lower part of something taller than ``max_height_m`` (an arm reaching
        down, a tall piece of furniture): pixels next to it, on the same surface (no depth step), lie just
        above the height limit."""
        cfg = self.config
        H, W = labels.shape
        y0, x0 = max(0, sl[0].start - 3), max(0, sl[1].start - 3)
        y1, x1 = min(H, sl[0].stop + 3), min(W, sl[1].stop + 3)
        reg = labels[y0:y1, x0:x1] == i
        z = depth[y0:y1, x0:x1].astype(np.float32)
        k = np.ones((5, 5), np.uint8)
        zr = np.where(reg & np.isfinite(z), z, np.float32(np.nan))
        zmax = cv2.dilate(np.nan_to_num(zr, nan=-np.inf), k)
        zmin = cv2.erode(np.nan_to_num(zr, nan=np.inf), k)
        h = height[y0:y1, x0:x1]
        thr = np.maximum(cfg.depth_jump_m, cfg.depth_jump_rel * np.nan_to_num(z, nan=0.0))
        with np.errstate(invalid="ignore"):
            above = (~reg & (h >= cfg.max_height_m) & (h < cfg.max_height_m + 0.1)
                     & (z <= zmax + thr) & (z >= zmin - thr))
        return int(above.sum()) >= 4

    def _regions(self, seed: np.ndarray, depth: np.ndarray, lab: np.ndarray | None,
                 grounded: np.ndarray | None = None, frag_px: float = 6.0,
                 flying: np.ndarray | None = None) -> np.ndarray:
        """Candidate regions of the seed mask: (H, W) int32 labels 0 (none) or 1..R.

        ``grounded``: (H, W) bool pixels at the table's height (see :meth:`_split_color`), or None;
        ``frag_px``: ``fragment_radius_m`` in pixels; ``flying``: (H, W) bool flying pixels (dropped from the
        depth, they still cut regions like the far side of a depth step), or None.
        """
        cfg = self.config
        n, comp, stats, _ = cv2.connectedComponentsWithStats(seed.astype(np.uint8), connectivity=8)
        cut = self._far_side_of_jumps(depth)
        if flying is not None:
            cut |= flying
        cut &= seed
        out = np.zeros(seed.shape, dtype=np.int32)
        nxt = 1
        for i in range(1, n):
            if stats[i, cv2.CC_STAT_AREA] < cfg.min_area_px:
                continue
            x, y, w, h = stats[i, :4]
            sl = (slice(y, y + h), slice(x, x + w))
            region = comp[sl] == i
            parts = self._split_depth(region, cut[sl], frag_px, depth[sl])
            pieces: list[np.ndarray] = []
            for p in parts:
                if lab is not None:
                    pieces.extend(self._split_color(p, lab[sl], cfg.max_color_splits,
                                                    None if grounded is None else grounded[sl], frag_px))
                else:
                    pieces.append(p)
            for p in pieces:
                # a closed rim (mug, glass, bowl) encloses a low inner bottom: it belongs to the object
                p = ndimage.binary_fill_holes(p) & (out[sl] == 0)
                if not p.any():
                    continue
                out[sl][p] = nxt
                nxt += 1
        return out

    def _far_side_of_jumps(self, depth: np.ndarray) -> np.ndarray:
        """(H, W) bool: pixels farther than a 4-neighbour by more than the step threshold."""
        cfg = self.config
        z = depth
        thr = np.maximum(cfg.depth_jump_m, cfg.depth_jump_rel * np.nan_to_num(z, nan=0.0))
        far = np.zeros(z.shape, dtype=bool)
        with np.errstate(invalid="ignore"):
            dv = z[1:, :] - z[:-1, :]  # >0: lower pixel is farther
            far[1:, :] |= dv > thr[1:, :]
            far[:-1, :] |= -dv > thr[:-1, :]
            du = z[:, 1:] - z[:, :-1]
            far[:, 1:] |= du > thr[:, 1:]
            far[:, :-1] |= -du > thr[:, :-1]
        return far

    def _split_depth(self, region: np.ndarray, cut: np.ndarray, frag_px: float = 6.0,
                     depth: np.ndarray | None = None) -> list[np.ndarray]:
        cfg = self.config
        if not cut.any():
            return [region]
        core = region & ~cut
        n, lbl = cv2.connectedComponents(core.astype(np.uint8), connectivity=4)
        if n <= 2:
            return [region]
        total = int(region.sum())
        min_px = max(cfg.min_area_px, int(cfg.min_fragment_fraction * total))
        lbl = _merge_small(lbl.astype(np.int32), region, min_px)
        parts = [lbl == k for k in range(1, int(lbl.max()) + 1)]
        return self._merge_fragments(_merge_enclosed(parts, depth), frag_px)

    def _merge_fragments(self, parts: list[np.ndarray], frag_px: float) -> list[np.ndarray]:
        """Merge into its neighbour a depth part that is a sliver of it.

        A part joins the largest part it touches when it is under a quarter of that part's size and thin (no
        pixel farther than ``frag_px`` from its edge: a strip along an occluding contour).
        """
        if len(parts) < 2:
            return parts
        parts = sorted(parts, key=lambda p: -int(p.sum()))
        changed = True
        while changed and len(parts) > 1:
            changed = False
            for j in range(len(parts) - 1, 0, -1):
                p = parts[j]
                ring = cv2.dilate(p.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & ~p
                nbrs = [k for k in range(len(parts)) if k != j and (ring & parts[k]).any()]
                if not nbrs:
                    continue
                k = max(nbrs, key=lambda k: int(parts[k].sum()))
                if p.sum() >= 0.25 * parts[k].sum():
                    continue
                thin = cv2.distanceTransform(np.pad(p, 1).astype(np.uint8), cv2.DIST_L2, 3).max() <= frag_px
                if thin:
                    parts[k] = parts[k] | p
                    del parts[j]
                    changed = True
                    break
        return parts

    def _split_color(self, region: np.ndarray, lab: np.ndarray, depth_left: int,
                     grounded: np.ndarray | None = None, frag_px: float = 6.0) -> list[np.ndarray]:
        """Split a region by colour; ``grounded`` (same shape, bool): pixels at the table's height.

        When the region shows its base (some grounded pixels), a colour part smaller than
        ``_STACKED_PART_FRACTION`` of the region must show a base of its own: a label band or a lid on one
        object is not a second object standing on the table (a large part may have its base hidden behind
        another object).
        """
        cfg = self.config
        total = int(region.sum())
        if depth_left <= 0 or total < 2 * cfg.min_area_px:
            return [region]
        feats = _chroma_features(lab[region])
        assign, centres = _two_means(feats)
        sep = float(np.linalg.norm(centres[0] - centres[1]))
        frac = min(np.mean(assign == 0), np.mean(assign == 1))
        if sep < cfg.color_split_distance or frac < cfg.color_min_fraction:
            return [region]
        img = np.zeros(region.shape, dtype=np.uint8)
        img[region] = (assign + 1).astype(np.uint8)
        img = cv2.medianBlur(img, 3)
        img[~region] = 0
        min_px = max(cfg.min_area_px, int(cfg.color_min_fraction * total))
        labels = np.zeros(region.shape, dtype=np.int32)
        nxt = 1
        for k in (1, 2):
            n, cc, stats, _ = cv2.connectedComponentsWithStats((img == k).astype(np.uint8), connectivity=4)
            for j in range(1, n):
                if stats[j, cv2.CC_STAT_AREA] >= min_px:
                    labels[cc == j] = nxt
                    nxt += 1
        if nxt <= 2:
            return [region]
        # a small part lying mostly along the region's outline is an edge artefact (colour and depth images
        # misregistered, shading at the silhouette), not an object: it goes back to its neighbours
        edge = cv2.distanceTransform(np.pad(region, 1).astype(np.uint8), cv2.DIST_L2, 3)[1:-1, 1:-1]
        edge = region & (edge <= frag_px)
        for k in range(1, nxt):
            part = labels == k
            if part.sum() < 0.25 * total and np.mean(edge[part]) > 0.7:
                labels[part] = 0
        kept = np.unique(labels[labels > 0])
        if len(kept) <= 1:
            return [region]
        remap = np.zeros(nxt, dtype=np.int32)
        remap[kept] = np.arange(1, len(kept) + 1, dtype=np.int32)
        labels = remap[labels]
        nxt = len(kept) + 1
        labels = _fill_nearest(labels, region)
        if grounded is not None and int((grounded & region).sum()) >= 3 and not (grounded & ~edge & region).any():
            # the base shows only along the outline (noise): no evidence either way
            grounded = None
        if grounded is not None and int((grounded & region).sum()) >= 3:
            # stacked parts (a lid, a label band above the object's body) stand on no base of their own
            for k in range(1, nxt):
                part = labels == k
                if int((grounded & part).sum()) < 3 and part.sum() < _STACKED_PART_FRACTION * total:
                    return [region]
        out: list[np.ndarray] = []
        for k in range(1, nxt):
            out.extend(self._split_color(labels == k, lab, depth_left - 1, grounded, frag_px))
        return out

    def _geometry_image(self, points: np.ndarray, height: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 image for GrabCut without colour: normal x, normal y, height above the table."""
        n = surface_normals(points)
        img = np.empty(height.shape + (3,), dtype=np.uint8)
        img[..., 0] = np.clip((n[..., 0] + 1.0) * 127.5, 0, 255).astype(np.uint8)
        img[..., 1] = np.clip((n[..., 1] + 1.0) * 127.5, 0, 255).astype(np.uint8)
        h = np.clip(np.nan_to_num(height, nan=0.0) / self.config.normal_image_height_m, 0.0, 1.0)
        img[..., 2] = (np.sqrt(h) * 255.0).astype(np.uint8)  # sqrt: a few mm above the table stand out
        return img

    def _refine_all(
        self,
        image: np.ndarray,
        labels: np.ndarray,
        height: np.ndarray,
        valid: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[list[np.ndarray], list[float]]:
        n_regions = int(labels.max())
        seeds = rng.integers(0, 2**31 - 1, size=n_regions)
        masks, scores = [], []
        claims = np.zeros(labels.shape, dtype=np.int32)
        for i in range(1, n_regions + 1):
            m = self._refine_one(image, labels, i, height, valid, int(seeds[i - 1]))
            seedmask = labels == i
            inter = np.logical_and(m, seedmask).sum()
            union = np.logical_or(m, seedmask).sum()
            masks.append(m)
            scores.append(float(inter / union) if union else 0.0)
            claims += m
        if (claims > 1).any():
            _, (ri, ci) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
            owner = labels[ri, ci]
            conflict = claims > 1
            for i, m in enumerate(masks, start=1):
                m[conflict & (owner != i)] = False
        return masks, scores

    def _refine_one(
        self,
        image: np.ndarray,
        labels: np.ndarray,
        i: int,
        height: np.ndarray,
        valid: np.ndarray,
        cv_seed: int,
    ) -> np.ndarray:
        cfg = self.config
        H, W = labels.shape
        region_full = labels == i
        box = _bbox(region_full)
        if box is None:
            return region_full
        x0, y0, x1, y1 = box
        m = max(cfg.margin_px, int(round(cfg.margin_frac * max(x1 - x0, y1 - y0))), cfg.ring_px + 2)
        X0, Y0, X1, Y1 = max(0, x0 - m), max(0, y0 - m), min(W, x1 + m), min(H, y1 + m)
        sl = (slice(Y0, Y1), slice(X0, X1))
        region = region_full[sl]
        others = (labels[sl] > 0) & ~region
        dist_out = cv2.distanceTransform((~region).astype(np.uint8), cv2.DIST_L2, 3)
        dist_in = cv2.distanceTransform(region.astype(np.uint8), cv2.DIST_L2, 3)
        core = dist_in > cfg.core_erode_px
        if not core.any():
            core = dist_in >= 0.5 * dist_in.max()
        tri = np.full(region.shape, cv2.GC_BGD, dtype=np.uint8)
        tri[dist_out <= cfg.ring_px] = cv2.GC_PR_BGD
        if cfg.table_background_m is not None:
            with np.errstate(invalid="ignore"):
                table = valid[sl] & (height[sl] < cfg.table_background_m)
            tri[table & (dist_out > cfg.table_background_gap_px)] = cv2.GC_BGD
        tri[others] = cv2.GC_BGD
        tri[region] = cv2.GC_PR_FGD
        tri[core] = cv2.GC_FGD
        sure_bg = tri == cv2.GC_BGD
        if not sure_bg.any() and not (tri == cv2.GC_PR_BGD).any():
            out = np.zeros((H, W), dtype=bool)
            out[sl] = region
            return out
        img = np.ascontiguousarray(image[sl])
        h, w = region.shape
        scale = min(1.0, cfg.grabcut_max_side / max(h, w))
        if scale < 1.0:
            size = (max(2, int(round(w * scale))), max(2, int(round(h * scale))))
            img_s = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
            tri_s = cv2.resize(tri, size, interpolation=cv2.INTER_NEAREST)
        else:
            img_s, tri_s = img, tri.copy()
        has_fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD)).any()
        has_bg = np.isin(tri_s, (cv2.GC_BGD, cv2.GC_PR_BGD)).any()
        if has_fg and has_bg:
            bgd = np.zeros((1, 65), np.float64)
            fgd = np.zeros((1, 65), np.float64)
            cv2.setRNGSeed(cv_seed)
            try:
                cv2.grabCut(img_s, tri_s, None, bgd, fgd, cfg.grabcut_iterations, cv2.GC_INIT_WITH_MASK)
                fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD))
            except cv2.error:  # degenerate colour model (e.g. a constant ROI): keep the seed
                fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD))
        else:
            fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD))
        if scale < 1.0:
            fg = cv2.resize(fg.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR) > 0.5
        fg = (fg | core) & ~sure_bg
        n, cc = cv2.connectedComponents(fg.astype(np.uint8), connectivity=8)
        if n > 2:
            keep = np.unique(cc[core & fg])
            fg = np.isin(cc, keep[keep > 0])
        fg = ndimage.binary_fill_holes(fg) & ~(others)
        out = np.zeros((H, W), dtype=bool)
        out[sl] = fg
        return out

    def _describe(
        self,
        mask: np.ndarray,
        score: float,
        rgb: np.ndarray | None,
        points: np.ndarray,
        height: np.ndarray,
        valid: np.ndarray,
        K: np.ndarray,
        plane: Plane,
    ) -> Detection:
        cfg = self.config
        bbox = _bbox(mask)
        if bbox is None:
            raise DetectionError("internal: an empty mask cannot be described")
        x0, y0, x1, y1 = bbox
        sl = (slice(y0, y1), slice(x0, x1))
        mask_c = mask[sl]
        vs, us = np.nonzero(mask_c)
        area = int(len(us))
        mv = mask_c & valid[sl]
        valid_frac = float(mv.sum()) / area
        pts = points[sl][mv].astype(np.float64)
        hts = height[sl][mv].astype(np.float64)
        if len(pts):
            centroid = np.median(pts, axis=0)
            z = pts[:, 2]
            area_m2 = float(np.sum(z * z) / (K[0, 0] * K[1, 1]) * (area / len(pts)))
            top = float(np.percentile(hts, 98))
            body = pts[hts > 0.5 * cfg.min_height_m]
            if len(body) < 3:
                body = pts
            e1 = np.cross(plane.normal, [1.0, 0.0, 0.0])
            if np.linalg.norm(e1) < 1e-6:
                e1 = np.cross(plane.normal, [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(plane.normal, e1)
            xy = np.stack([body @ e1, body @ e2], axis=1)
            xy -= xy.mean(axis=0)
            if len(xy) >= 3:
                _, _, vt = np.linalg.svd(xy, full_matrices=False)
                proj = xy @ vt.T
                ext = np.percentile(proj, 99, axis=0) - np.percentile(proj, 1, axis=0)
            else:
                ext = np.zeros(2)
            size = np.array([max(ext), min(ext), max(top, 0.0)], dtype=np.float64)
        else:
            centroid = np.full(3, np.nan)
            area_m2, top, size = float("nan"), float("nan"), np.full(3, np.nan)
        mean_rgb = None
        color = None
        if rgb is not None:
            inner = cv2.erode(mask_c.astype(np.uint8), _disk(2), borderType=cv2.BORDER_CONSTANT, borderValue=0)
            inner = inner.astype(bool) if inner.sum() >= 10 else mask_c
            px = rgb[sl][inner]
            mean_rgb = px.mean(axis=0) / 255.0
            color = dominant_color_name(px)
        return Detection(
            mask=mask,
            bbox=bbox,
            score=float(score) * valid_frac,
            centroid_px=(float(us.mean()) + x0, float(vs.mean()) + y0),
            centroid_cam=centroid,
            mean_rgb=mean_rgb,
            color=color,
            area_px=area,
            area_m2=area_m2,
            size_m=size,
            height_m=top,
        )


def _relabel(d: Detection, label: int) -> Detection:
    from dataclasses import replace

    return replace(d, label=label)
