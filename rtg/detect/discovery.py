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

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from rtg.camera import backproject_image, check_depth, check_intrinsics, valid_mask
from rtg.detect.discovery_config import DiscoveryConfig
from rtg.detect.geometry import Plane, check_rgb
from rtg.detect.grabcut import describe, geometry_image, refine_all, relabel
from rtg.detect.masks import (
    STACKED_PART_FRACTION,
    chroma_features,
    disk,
    fill_nearest,
    flying_pixels,
    merge_enclosed,
    merge_small,
    two_means,
    view_angle_deg,
)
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
            flying = flying_pixels(depth, valid, *cfg.depth_jump)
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
            closed = cv2.morphologyEx(seed.astype(np.uint8), cv2.MORPH_CLOSE, disk(cfg.hole_bridge_px)).astype(bool)
            seed |= closed & ~valid
        if cfg.open_radius_px > 0:
            seed = cv2.morphologyEx(seed.astype(np.uint8), cv2.MORPH_OPEN, disk(cfg.open_radius_px)).astype(bool)
        zt_med = float(np.median(zt)) if len(zt) else 1.0
        frag_px = max(1.0, cfg.fragment_radius_m * float(K[0, 0]) / max(zt_med, 1e-3))
        grounded = None
        if view_angle_deg(table, K) > cfg.base_view_angle_deg:
            with np.errstate(invalid="ignore"):
                grounded = seed & (height < cfg.rest_tolerance_m + np.maximum(cfg.plane_threshold_m, 3 * sigma0 * z**2))
        labels = self._regions(seed, depth, rgb if cfg.split_by_color else None, grounded, frag_px, flying)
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
                image = geometry_image(self.config, filled, plane.height(filled).astype(np.float32))
            masks, scores = refine_all(self.config, image, labels, height, valid, rng)
        else:
            masks = [labels == i for i in range(1, n_regions + 1)]
            scores = [1.0] * n_regions
        dets = []
        for m, s in zip(masks, scores):
            if int(m.sum()) < cfg.min_area_px:
                continue
            dets.append(describe(self.config, m, s, rgb, points, height, valid, K, plane))
        dets.sort(key=lambda d: (d.centroid_px[0], d.centroid_px[1]))
        dets = [relabel(d, i) for i, d in enumerate(dets)]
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
        thr = np.maximum(cfg.depth_jump[0], cfg.depth_jump[1] * np.nan_to_num(z, nan=0.0))
        with np.errstate(invalid="ignore"):
            above = (~reg & (h >= cfg.max_height_m) & (h < cfg.max_height_m + 0.1)
                     & (z <= zmax + thr) & (z >= zmin - thr))
        return int(above.sum()) >= 4

    def _regions(self, seed: np.ndarray, depth: np.ndarray, rgb: np.ndarray | None,
                 grounded: np.ndarray | None = None, frag_px: float = 6.0,
                 flying: np.ndarray | None = None) -> np.ndarray:
        """Candidate regions of the seed mask: (H, W) int32 labels 0 (none) or 1..R.

        ``rgb``: (H, W, 3) uint8 colour, whose CIELAB values split a region by colour (converted in each
        region's bounding box only), or None (no colour split);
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
            lab = None if rgb is None else cv2.cvtColor(np.ascontiguousarray(rgb[sl]), cv2.COLOR_RGB2LAB)
            for p in parts:
                if lab is not None:
                    pieces.extend(self._split_color(p, lab, cfg.max_color_splits,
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
        thr = np.maximum(cfg.depth_jump[0], cfg.depth_jump[1] * np.nan_to_num(z, nan=0.0))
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
        lbl = merge_small(lbl.astype(np.int32), region, min_px)
        parts = [lbl == k for k in range(1, int(lbl.max()) + 1)]
        return self._merge_fragments(merge_enclosed(parts, depth), frag_px)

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
        ``STACKED_PART_FRACTION`` of the region must show a base of its own: a label band or a lid on one
        object is not a second object standing on the table (a large part may have its base hidden behind
        another object).
        """
        cfg = self.config
        total = int(region.sum())
        if depth_left <= 0 or total < 2 * cfg.min_area_px:
            return [region]
        feats = chroma_features(lab[region])
        assign, centres = two_means(feats)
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
        labels = fill_nearest(labels, region)
        if grounded is not None and int((grounded & region).sum()) >= 3 and not (grounded & ~edge & region).any():
            # the base shows only along the outline (noise): no evidence either way
            grounded = None
        if grounded is not None and int((grounded & region).sum()) >= 3:
            # stacked parts (a lid, a label band above the object's body) stand on no base of their own
            for k in range(1, nxt):
                part = labels == k
                if int((grounded & part).sum()) < 3 and part.sum() < STACKED_PART_FRACTION * total:
                    return [region]
        out: list[np.ndarray] = []
        for k in range(1, nxt):
            out.extend(self._split_color(labels == k, lab, depth_left - 1, grounded, frag_px))
        return out
