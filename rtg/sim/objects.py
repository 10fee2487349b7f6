"""Object sets of the simulated world: ``train`` / ``test`` from ``pybullet_data/random_urdfs``, ``primitives``.

``random_urdfs`` holds 1000 procedurally generated objects; as in KukaDiverseObjectEnv, the folders whose
name does not end in 0 are the ``train`` split (900) and those ending in 0 the ``test`` split (100). At the
URDFs' own mesh scale (0.015) they are ~10 cm blobs, often too wide for the Panda's 8 cm jaw. Each split
therefore gets ONE global scale factor, chosen from the objects' mesh sizes so that
:data:`GRASPABLE_FRACTION` (90 %) of them have a graspable width under :data:`GRASPABLE_WIDTH` (7 cm).
The graspable width of an object is the smaller horizontal side (x or y, URDF frame, z up) of its collision
mesh's axis-aligned bounding box after scaling.

Sizes come from the OBJ vertices (no simulation) and are cached per process. One asset of
``pybullet_data`` is defective: ``random_urdfs/168`` has only NaN vertices (PyBullet loads it as an empty
body); it is left out of the ``train`` split with a logged warning, so ``train`` lists 899 assets.

``primitives`` are the six shapes of :mod:`rtg.sim.primitives` (``data/objects/primitives``), at scale 1.

The world loads an asset with ``client.loadURDF(str(asset.urdf), globalScaling=asset.scale)`` and then sets
``mass`` and ``friction`` with ``client.changeDynamics(body, -1, mass=asset.mass, lateralFriction=asset.friction)``.
"""

from __future__ import annotations

import functools
import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data

from rtg.errors import AssetError, ConfigError
from rtg.sim.primitives import PRIMITIVE_FRICTION, PRIMITIVE_MASSES, PRIMITIVE_NAMES, build_primitive, primitive_urdf

__all__ = [
    "GRASPABLE_FRACTION",
    "GRASPABLE_WIDTH",
    "RANDOM_URDF_FRICTION",
    "RANDOM_URDF_MASS",
    "SPLITS",
    "ObjectAsset",
    "asset_vertices",
    "list_assets",
    "native_extent",
    "random_urdfs_dir",
    "size_report",
    "split_scale",
    "world_aabb",
]

_log = logging.getLogger(__name__)

SPLITS: tuple[str, ...] = ("train", "test", "primitives")
"""The valid object splits."""

GRASPABLE_WIDTH: float = 0.07
"""Metres: an object is graspable by the 8 cm Panda jaw when its graspable width is below this."""

GRASPABLE_FRACTION: float = 0.90
"""Fraction of a random_urdfs split whose graspable width is below :data:`GRASPABLE_WIDTH` after scaling."""

RANDOM_URDF_MASS: float = 0.1
"""kg, every random_urdfs object (the URDFs say 0.1 too)."""

RANDOM_URDF_FRICTION: float = 0.8
"""Lateral friction of every random_urdfs object (the URDFs say 1.0; the world overrides it)."""


@dataclass(frozen=True)
class ObjectAsset:
    """One object that a scene can contain.

    Attributes:
        name: ``"random_urdfs/<NNN>"`` or ``"primitives/<name>"``.
        urdf: path of the URDF file.
        scale: total scale to pass as ``loadURDF(globalScaling=scale)``, relative to the URDF as written
            (a random_urdfs URDF's own mesh scale 0.015 stays and is multiplied by this).
        mass: kg, to set with ``changeDynamics``.
        friction: lateral friction coefficient, to set with ``changeDynamics``.
        extent: (3,) metres, size of the collision mesh's axis-aligned bounding box at ``scale``, URDF frame
            (x, y, z); PyBullet's own ``getAABB`` adds its collision margins (up to ~4 mm a side).
        split: the split the asset was listed for.
    """

    name: str
    urdf: Path
    scale: float
    mass: float
    friction: float
    extent: tuple[float, float, float] = (0.0, 0.0, 0.0)
    split: str = ""

    @property
    def graspable_width(self) -> float:
        """Metres: the smaller horizontal side of :attr:`extent` (min of x and y)."""
        return float(min(self.extent[0], self.extent[1]))


def random_urdfs_dir() -> Path:
    """``pybullet_data/random_urdfs``.

    Raises:
        AssetError: pybullet_data has no random_urdfs folder.
    """
    root = Path(pybullet_data.getDataPath()) / "random_urdfs"
    if not root.is_dir():
        raise AssetError(f"random_urdfs folder {root} is missing (expected in the pybullet_data package)")
    return root


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise ConfigError(f"object split: expected one of {SPLITS}, found {split!r}")


def _rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _obj_vertices(path: Path) -> np.ndarray:
    """(V, 3) float64 vertices of an OBJ file, as written."""
    if not path.is_file():
        raise AssetError(f"mesh {path} is missing (referenced by its URDF)")
    rows = [line.split()[1:4] for line in path.read_text(errors="replace").splitlines() if line.startswith("v ")]
    try:
        v = np.array(rows, dtype=np.float64).reshape(-1, 3)
    except ValueError as exc:
        raise AssetError(f"mesh {path}: expected 'v x y z' vertex lines, found unreadable ones ({exc})") from exc
    return v


def _urdf_mesh_vertices(urdf: Path) -> np.ndarray:
    """(V, 3) float64 vertices of a URDF's collision meshes, metres, link frame, at the URDF's own scale."""
    if not urdf.is_file():
        raise AssetError(f"URDF {urdf} is missing")
    try:
        tree = ET.parse(urdf)
    except ET.ParseError as exc:
        raise AssetError(f"URDF {urdf} is not valid XML: {exc}") from exc
    pts = []
    for col in tree.getroot().iter("collision"):
        mesh = col.find("geometry/mesh")
        if mesh is None:
            continue
        scale = np.array([float(s) for s in mesh.get("scale", "1 1 1").split()])
        v = _obj_vertices(urdf.parent / mesh.get("filename", "")) * scale
        origin = col.find("origin")
        if origin is not None:
            xyz = np.array([float(s) for s in origin.get("xyz", "0 0 0").split()])
            rpy = tuple(float(s) for s in origin.get("rpy", "0 0 0").split())
            v = v @ _rpy_matrix(rpy).T + xyz  # type: ignore[arg-type]
        pts.append(v)
    if not pts:
        raise AssetError(f"URDF {urdf}: expected at least one <collision> mesh, found none")
    return np.concatenate(pts)


def native_extent(urdf: Path) -> np.ndarray:
    """Axis-aligned bounding-box size of a single-link URDF's collision meshes, at the URDF's own scale.

    Args:
        urdf: URDF whose ``<collision>`` elements hold ``<mesh filename=… scale=…>`` (OBJ) geometry;
            collision origins (xyz, rpy) are applied.

    Returns:
        (3,) float64 metres (x, y, z), URDF frame; all NaN when a mesh has a non-finite vertex or none.

    Raises:
        AssetError: the URDF or a mesh it names is missing or unreadable, or it has no collision mesh.
    """
    v = _urdf_mesh_vertices(urdf)
    if len(v) == 0 or not np.all(np.isfinite(v)):
        return np.full(3, np.nan)  # PyBullet cannot build a hull from such a mesh either
    return v.max(axis=0) - v.min(axis=0)


@functools.lru_cache(maxsize=8)
def _random_urdf_table(root: str, split: str) -> tuple[tuple[str, Path, tuple[float, float, float]], ...]:
    """(folder name, urdf, native extent) per usable asset of a split; cached per process."""
    base = Path(root)
    folders = sorted(p.name for p in base.iterdir() if p.is_dir() and not p.name.startswith("."))
    chosen = [f for f in folders if f.endswith("0") == (split == "test")]
    out = []
    for f in chosen:
        urdf = base / f / f"{f}.urdf"
        ext = native_extent(urdf)
        if not np.all(np.isfinite(ext)) or np.any(ext <= 0):
            _log.warning("random_urdfs/%s: collision mesh has no finite extent (%s); left out of %r", f, ext, split)
            continue
        out.append((f, urdf, (float(ext[0]), float(ext[1]), float(ext[2]))))
    return tuple(out)


@functools.cache
def _primitive_extent(name: str) -> tuple[float, float, float]:
    ext = build_primitive(name).extent
    return (float(ext[0]), float(ext[1]), float(ext[2]))


def split_scale(widths: np.ndarray) -> float:
    """The one scale factor of a split: :data:`GRASPABLE_FRACTION` of ``widths`` × scale below 7 cm.

    ``GRASPABLE_WIDTH / quantile(widths, GRASPABLE_FRACTION)``, rounded down to 3 decimals.

    Args:
        widths: (N,) float, metres, graspable widths at scale 1, N ≥ 1, all > 0.

    Raises:
        ConfigError: empty or non-positive widths.
    """
    w = np.asarray(widths, dtype=np.float64)
    if w.ndim != 1 or len(w) == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ConfigError(f"widths: expected a non-empty (N,) array of positive metres, found {w!r}")
    q = float(np.quantile(w, GRASPABLE_FRACTION))
    return math.floor(GRASPABLE_WIDTH / q * 1000.0) / 1000.0


def list_assets(split: str, *, root: Path | None = None) -> list[ObjectAsset]:
    """The assets of one split, sorted by name.

    Args:
        split: ``"train"``, ``"test"`` or ``"primitives"``.
        root: random_urdfs folder to read instead of pybullet_data's (train / test only; for tests and
            user object sets laid out the same way: ``<root>/<NNN>/<NNN>.urdf``).

    Returns:
        Frozen :class:`ObjectAsset` records; the same list (equal values) every call.

    Raises:
        ConfigError: unknown split (names it and the valid ones).
        AssetError: a URDF or mesh file is missing or unreadable.
    """
    _check_split(split)
    if split == "primitives":
        assets = []
        for name in PRIMITIVE_NAMES:
            urdf = primitive_urdf(name)
            assets.append(
                ObjectAsset(
                    name=f"primitives/{name}",
                    urdf=urdf,
                    scale=1.0,
                    mass=PRIMITIVE_MASSES[name],
                    friction=PRIMITIVE_FRICTION,
                    extent=_primitive_extent(name),
                    split=split,
                )
            )
        return assets
    base = Path(root) if root is not None else random_urdfs_dir()
    if not base.is_dir():
        raise AssetError(f"object folder {base} is missing")
    table = _random_urdf_table(str(base.resolve()), split)
    if not table:
        raise AssetError(f"object folder {base}: no usable assets for split {split!r}")
    widths = np.array([min(e[0], e[1]) for _, _, e in table])
    scale = split_scale(widths)
    return [
        ObjectAsset(
            name=f"random_urdfs/{f}",
            urdf=urdf,
            scale=scale,
            mass=RANDOM_URDF_MASS,
            friction=RANDOM_URDF_FRICTION,
            extent=(e[0] * scale, e[1] * scale, e[2] * scale),
            split=split,
        )
        for f, urdf, e in table
    ]


def size_report(split: str, *, percentiles: tuple[float, ...] = (5, 25, 50, 75, 90, 95)) -> dict:
    """Size distribution of a split before and after its scale factor.

    Args:
        split: one of :data:`SPLITS`.
        percentiles: which percentiles to report, in [0, 100].

    Returns:
        JSON-ready dict: ``split``, ``n``, ``scale``, ``graspable_width_m``, ``percentiles``, and for
        ``"native"`` (the URDF as written) and ``"scaled"`` (at ``scale``) the percentiles (metres) of
        ``smallest`` / ``median`` / ``largest`` AABB side and ``graspable_width`` (min of x, y), plus
        ``fraction_graspable`` (graspable width below :data:`GRASPABLE_WIDTH`).

    Raises:
        ConfigError: unknown split or percentiles outside [0, 100].
        AssetError: a file is missing.
    """
    if any(not 0.0 <= q <= 100.0 for q in percentiles):
        raise ConfigError(f"percentiles: expected values in [0, 100], found {percentiles}")
    assets = list_assets(split)
    scale = assets[0].scale
    scaled = np.array([a.extent for a in assets])
    out: dict = {
        "split": split,
        "n": len(assets),
        "scale": scale,
        "graspable_width_m": GRASPABLE_WIDTH,
        "percentiles": list(percentiles),
    }
    for key, ext in (("native", scaled / scale), ("scaled", scaled)):
        sides = np.sort(ext, axis=1)
        width = np.minimum(ext[:, 0], ext[:, 1])
        out[key] = {
            "smallest": np.percentile(sides[:, 0], percentiles).round(5).tolist(),
            "median": np.percentile(sides[:, 1], percentiles).round(5).tolist(),
            "largest": np.percentile(sides[:, 2], percentiles).round(5).tolist(),
            "graspable_width": np.percentile(width, percentiles).round(5).tolist(),
            "fraction_graspable": round(float(np.mean(width < GRASPABLE_WIDTH)), 4),
        }
    return out


@functools.lru_cache(maxsize=256)
def _cached_vertices(name: str, urdf: str, scale: float) -> np.ndarray:
    if name.startswith("primitives/"):
        v = build_primitive(name.split("/", 1)[1]).visual.vertices * scale
    else:
        v = _urdf_mesh_vertices(Path(urdf)) * scale
    v = np.ascontiguousarray(v)
    v.setflags(write=False)
    return v


def asset_vertices(asset: ObjectAsset) -> np.ndarray:
    """Collision-surface vertices of an asset at its scale (cached per process).

    Args:
        asset: from :func:`list_assets`.

    Returns:
        (V, 3) float64 read-only array, metres, in the asset's URDF link frame, scaled by ``asset.scale``
        (the primitives' polygonal visual surface, which their collision geometry follows to < 0.2 mm).

    Raises:
        AssetError: a file is missing.
    """
    return _cached_vertices(asset.name, str(asset.urdf), float(asset.scale))


def world_aabb(client: object, body_id: int, asset: ObjectAsset) -> tuple[np.ndarray, np.ndarray]:
    """Tight world-frame axis-aligned bounding box of a loaded asset, from its vertices and current pose.

    PyBullet's ``getAABB`` of a rotated compound body is the bounding box of its rotated local box, which
    can be several centimetres too large (e.g. 3.8 cm below the true lowest point of ``random_urdfs/690``
    resting on a plane); this one is tight up to the collision margin (~1 mm).

    Args:
        client: the ``BulletClient`` the body lives in.
        body_id: PyBullet body id of ``asset`` loaded with ``globalScaling=asset.scale``.
        asset: the asset.

    Returns:
        (lo (3,), hi (3,)) float64, metres, world frame.
    """
    pos, orn = client.getBasePositionAndOrientation(body_id)  # type: ignore[attr-defined]
    info = client.getDynamicsInfo(body_id, -1)  # type: ignore[attr-defined]
    inv_pos, inv_orn = client.invertTransform(info[3], info[4])  # type: ignore[attr-defined]
    link_pos, link_orn = client.multiplyTransforms(pos, orn, inv_pos, inv_orn)  # type: ignore[attr-defined]
    rot = np.array(client.getMatrixFromQuaternion(link_orn)).reshape(3, 3)  # type: ignore[attr-defined]
    w = asset_vertices(asset) @ rot.T + np.asarray(link_pos)
    return w.min(axis=0), w.max(axis=0)
