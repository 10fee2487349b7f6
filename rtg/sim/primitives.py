"""The six primitive objects of the seed paper, generated procedurally as OBJ meshes and URDFs.

Sphere, glass (a tapered, open, thin-walled cup), cylinder, mug (a hollow cup with a handle), cuboid and a
five-pointed star prism, all sized for a Panda parallel-jaw gripper (8 cm opening). They are both an object
set of the simulated world (``object_split="primitives"``) and the benchmark objects of the Bayesian grasp
search.

Each object ``<name>`` lives in ``data/objects/primitives/<name>/``:

* ``<name>.obj``: the visual mesh (one closed surface per part, outward faces, flat per-face normals), metres;
* ``<name>_cNN.obj``: one convex collision piece each, for the concave shapes;
* ``<name>.urdf``: one link; the visual mesh, the collision geometry, mass, inertia, friction.

PyBullet replaces a dynamic body's collision mesh by ONE convex hull, which would fill the inside of the glass
and the mug and the star's valleys. The concave shapes therefore have compound collision geometry: several
``<collision>`` elements, each a convex piece (wall panels, a bottom disc, handle segments, star tips), whose
union is the solid. The convex shapes use PyBullet's exact primitives (sphere, cylinder, box).

Object frame: origin on the object's axis at half its height (the star's centre, the cuboid's centre), z up
(the object stands upright on the plane z = −height/2). The mug's handle points along +x; the star's first
tip points along +x. Inertia is that of a uniform solid of the given mass, computed from the collision
pieces.

Generation uses NumPy only (and SciPy's convex hull for the collision pieces' faces and mass properties) and
is deterministic: the same code writes the same bytes. ``scripts/make_primitives.py`` regenerates the shipped
files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

from rtg.errors import ConfigError
from rtg.jsonio import atomic_path
from rtg.paths import data_path

__all__ = [
    "PRIMITIVE_NAMES",
    "PRIMITIVE_FRICTION",
    "PRIMITIVE_MASSES",
    "CollisionPiece",
    "Mesh",
    "PrimitiveSpec",
    "build_primitive",
    "default_primitives_dir",
    "generate_primitives",
    "mass_properties",
    "primitive_dir",
    "primitive_urdf",
    "write_primitive",
]

PRIMITIVE_NAMES: tuple[str, ...] = ("sphere", "glass", "cylinder", "mug", "cuboid", "star_prism")
"""The six shapes of the seed paper, in the paper's order."""

PRIMITIVE_MASSES: dict[str, float] = {
    "sphere": 0.10,
    "glass": 0.12,
    "cylinder": 0.15,
    "mug": 0.20,
    "cuboid": 0.15,
    "star_prism": 0.10,
}
"""Mass of each primitive, kg."""

PRIMITIVE_FRICTION: float = 0.8
"""Lateral friction coefficient of every primitive (PyBullet combines it with the other body's by product)."""

ROLLING_FRICTION: float = 0.0005
SPINNING_FRICTION: float = 0.001

# --- nominal dimensions, metres ---------------------------------------------------------------------------
SPHERE_RADIUS = 0.0275
GLASS_TOP_RADIUS = 0.0325
GLASS_BOTTOM_RADIUS = 0.025
GLASS_HEIGHT = 0.10
GLASS_WALL = 0.003  # horizontal wall thickness
GLASS_BASE = 0.005  # bottom thickness
CYLINDER_RADIUS = 0.025
CYLINDER_HEIGHT = 0.10
MUG_RADIUS = 0.0325
MUG_HEIGHT = 0.08
MUG_WALL = 0.0035
MUG_BASE = 0.006
MUG_HANDLE_ARC_RADIUS = 0.020  # centre line of the handle, a half circle in the xz-plane
MUG_HANDLE_TUBE_RADIUS = 0.004
CUBOID_SIZE = (0.04, 0.06, 0.09)
STAR_OUTER_RADIUS = 0.035
STAR_INNER_RADIUS = 0.016
STAR_HEIGHT = 0.05

N_AROUND = 24  # angular segments of the glass and mug (visual and collision share them)
N_AROUND_SMOOTH = 32  # angular segments of the sphere and cylinder visual meshes
N_SPHERE_RINGS = 16
N_HANDLE_SEGMENTS = 8
N_HANDLE_SIDES = 8


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh.

    Attributes:
        vertices: (V, 3) float64, metres, object frame.
        faces: (F, 3) int64 vertex indices (0-based), counter-clockwise seen from outside.
    """

    vertices: np.ndarray
    faces: np.ndarray

    def face_normals(self) -> np.ndarray:
        """(F, 3) float64 unit outward normals."""
        v = self.vertices[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def signed_volume(self) -> float:
        """Enclosed volume by the divergence theorem, m³ (positive for a closed outward-oriented surface)."""
        v = self.vertices[self.faces]
        return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


@dataclass(frozen=True, eq=False)
class CollisionPiece:
    """One convex ``<collision>`` element.

    Attributes:
        kind: ``"mesh"`` (a convex hull of ``points``), ``"sphere"``, ``"cylinder"`` or ``"box"``.
        points: (P, 3) float64, metres, object frame: the hull's vertices for ``"mesh"``; for the analytic kinds
            a dense polytope approximation, used only for mass properties.
        size: kind parameters, metres: sphere (radius,), cylinder (radius, length), box (sx, sy, sz);
            empty for ``"mesh"``. Analytic pieces are centred on the object origin, axis-aligned.
    """

    kind: str
    points: np.ndarray
    size: tuple[float, ...] = ()


@dataclass(frozen=True, eq=False)
class PrimitiveSpec:
    """Everything needed to write one primitive's files.

    Attributes:
        name: one of :data:`PRIMITIVE_NAMES`.
        visual: the visual mesh, object frame, metres.
        pieces: the convex collision pieces; their union is the solid.
        mass: kg.
        friction: lateral friction coefficient.
        extent: (3,) float64, nominal axis-aligned size of the object, metres.
    """

    name: str
    visual: Mesh
    pieces: list[CollisionPiece] = field(default_factory=list)
    mass: float = 0.1
    friction: float = PRIMITIVE_FRICTION
    extent: np.ndarray = field(default_factory=lambda: np.zeros(3))


# --- mesh construction -------------------------------------------------------------------------------------


def _orient_faces(vertices: np.ndarray, faces: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Flip faces whose normal points against ``outward`` (F, 3); drop degenerate faces."""
    v = vertices[faces]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    area2 = np.linalg.norm(n, axis=1)
    keep = area2 > 1e-14
    flip = np.einsum("ij,ij->i", n, outward) < 0
    out = faces.copy()
    out[flip] = out[flip][:, [0, 2, 1]]
    return out[keep]


def _lathe(profile: list[tuple[float, float]], n: int, phase: float = 0.0) -> Mesh:
    """Revolve a closed (r, z) profile about the z axis.

    Args:
        profile: points (r ≥ 0, z) from the axis back to the axis, counter-clockwise in the (r, z) half-plane
            (the solid on the left of the direction of travel); points with r == 0 lie on the axis.
        n: angular segments.
        phase: angle of the first segment boundary, radians.

    Returns:
        A closed, outward-oriented mesh.
    """
    theta = phase + 2.0 * np.pi * np.arange(n) / n
    verts: list[np.ndarray] = []
    index: list[np.ndarray] = []  # per profile point: (n,) vertex indices
    count = 0
    for r, z in profile:
        if r == 0.0:
            verts.append(np.array([[0.0, 0.0, z]]))
            index.append(np.full(n, count))
            count += 1
        else:
            verts.append(np.stack([r * np.cos(theta), r * np.sin(theta), np.full(n, z)], axis=1))
            index.append(count + np.arange(n))
            count += n
    vertices = np.concatenate(verts)
    faces = []
    outward = []
    for i in range(len(profile) - 1):
        (r0, z0), (r1, z1) = profile[i], profile[i + 1]
        nr, nz = z1 - z0, -(r1 - r0)  # right of the travel direction = outward
        for j in range(n):
            jn = (j + 1) % n
            a, b, c, d = index[i][j], index[i][jn], index[i + 1][jn], index[i + 1][j]
            mid = theta[j] + np.pi / n
            out = np.array([nr * np.cos(mid), nr * np.sin(mid), nz])
            faces += [(a, b, c), (a, c, d)]
            outward += [out, out]
    f = _orient_faces(vertices, np.array(faces, dtype=np.int64), np.array(outward))
    return Mesh(vertices, f)


def _prism(polygon: np.ndarray, z0: float, z1: float) -> Mesh:
    """Extrude a simple polygon (star-shaped about the origin) from z0 to z1.

    Args:
        polygon: (P, 2) float64 vertices, counter-clockwise, star-shaped with respect to (0, 0).
        z0, z1: bottom and top, metres, z0 < z1.
    """
    p = len(polygon)
    bottom = np.column_stack([polygon, np.full(p, z0)])
    top = np.column_stack([polygon, np.full(p, z1)])
    vertices = np.concatenate([bottom, top, [[0.0, 0.0, z0], [0.0, 0.0, z1]]])
    cb, ct = 2 * p, 2 * p + 1
    faces, outward = [], []
    for i in range(p):
        j = (i + 1) % p
        faces += [(cb, j, i), (ct, p + i, p + j), (i, j, p + j), (i, p + j, p + i)]
        edge = polygon[j] - polygon[i]
        side = np.array([edge[1], -edge[0], 0.0])
        outward += [np.array([0, 0, -1.0]), np.array([0, 0, 1.0]), side, side]
    f = _orient_faces(vertices, np.array(faces, dtype=np.int64), np.array(outward))
    return Mesh(vertices, f)


def _box_mesh(size: tuple[float, float, float]) -> Mesh:
    """Axis-aligned box centred on the origin."""
    hx, hy, hz = (0.5 * s for s in size)
    square = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return _prism(square, -hz, hz)


def _tube_rings(n_seg: int, n_sides: int) -> list[np.ndarray]:
    """Cross-section rings of the mug handle: (n_seg + 1) arrays (n_sides, 3) along a half circle."""
    cx = MUG_RADIUS - 0.5 * MUG_WALL
    phi = np.linspace(-0.5 * np.pi, 0.5 * np.pi, n_seg + 1)
    psi = 2.0 * np.pi * np.arange(n_sides) / n_sides  # a vertex points away from the arc centre
    rings = []
    for f in phi:
        centre = np.array([cx + MUG_HANDLE_ARC_RADIUS * np.cos(f), 0.0, MUG_HANDLE_ARC_RADIUS * np.sin(f)])
        radial = np.array([np.cos(f), 0.0, np.sin(f)])  # in the xz-plane, away from the arc centre
        binormal = np.array([0.0, 1.0, 0.0])
        ring = centre + MUG_HANDLE_TUBE_RADIUS * (np.outer(np.cos(psi), radial) + np.outer(np.sin(psi), binormal))
        rings.append(ring)
    return rings


def _tube_mesh(rings: list[np.ndarray]) -> Mesh:
    """Closed tube through the rings, with flat end caps."""
    m = len(rings[0])
    k = len(rings)
    centres = [r.mean(axis=0) for r in rings]
    vertices = np.concatenate([*rings, [centres[0], centres[-1]]])
    c0, c1 = k * m, k * m + 1
    faces, outward = [], []
    for s in range(k - 1):
        for i in range(m):
            j = (i + 1) % m
            a, b, c, d = s * m + i, s * m + j, (s + 1) * m + j, (s + 1) * m + i
            mid = 0.25 * (vertices[a] + vertices[b] + vertices[c] + vertices[d])
            out = mid - 0.5 * (centres[s] + centres[s + 1])
            faces += [(a, b, c), (a, c, d)]
            outward += [out, out]
    t0 = centres[0] - centres[1]
    t1 = centres[-1] - centres[-2]
    for i in range(m):
        j = (i + 1) % m
        faces += [(c0, i, j), (c1, (k - 1) * m + i, (k - 1) * m + j)]
        outward += [t0, t1]
    f = _orient_faces(vertices, np.array(faces, dtype=np.int64), np.array(outward))
    return Mesh(vertices, f)


def _merge(meshes: list[Mesh]) -> Mesh:
    verts, faces, off = [], [], 0
    for m in meshes:
        verts.append(m.vertices)
        faces.append(m.faces + off)
        off += len(m.vertices)
    return Mesh(np.concatenate(verts), np.concatenate(faces))


def _cup(top_r: float, bottom_r: float, height: float, wall: float, base: float) -> tuple[Mesh, list[CollisionPiece]]:
    """A thin-walled open cup (outer radius linear in z), its visual mesh and its convex collision pieces."""
    zb, zt = -0.5 * height, 0.5 * height
    zi = zb + base

    def r_out(z: float) -> float:
        return bottom_r + (top_r - bottom_r) * (z - zb) / height

    profile = [
        (0.0, zb),
        (bottom_r, zb),
        (top_r, zt),
        (top_r - wall, zt),
        (r_out(zi) - wall, zi),
        (0.0, zi),
    ]
    visual = _lathe(profile, N_AROUND)
    theta = 2.0 * np.pi * np.arange(N_AROUND + 1) / N_AROUND
    c, s = np.cos(theta), np.sin(theta)
    # bottom disc: the full frustum between zb and zi
    ring_b = np.column_stack([bottom_r * c[:-1], bottom_r * s[:-1], np.full(N_AROUND, zb)])
    ring_i = np.column_stack([r_out(zi) * c[:-1], r_out(zi) * s[:-1], np.full(N_AROUND, zi)])
    pieces = [CollisionPiece("mesh", np.concatenate([ring_b, ring_i]))]
    # wall panels between zi and zt, one per angular segment
    for j in range(N_AROUND):
        pts = []
        for z, r in ((zi, r_out(zi)), (zt, top_r)):
            for rr in (r, r - wall):
                for k in (j, j + 1):
                    pts.append((rr * c[k], rr * s[k], z))
        pieces.append(CollisionPiece("mesh", np.array(pts)))
    return visual, pieces


def _star_polygon() -> np.ndarray:
    """(10, 2) star outline, counter-clockwise, tips at angles 0, 72°, …; inner vertices halfway between."""
    ang = np.pi * np.arange(10) / 5.0
    rad = np.where(np.arange(10) % 2 == 0, STAR_OUTER_RADIUS, STAR_INNER_RADIUS)
    return np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])


def build_primitive(name: str) -> PrimitiveSpec:
    """Construct the meshes and collision pieces of one primitive (nothing is written).

    Args:
        name: one of :data:`PRIMITIVE_NAMES`.

    Raises:
        ConfigError: unknown name.
    """
    if name not in PRIMITIVE_NAMES:
        raise ConfigError(f"primitive name: expected one of {PRIMITIVE_NAMES}, found {name!r}")
    mass = PRIMITIVE_MASSES[name]
    if name == "sphere":
        phi = np.linspace(0.0, np.pi, N_SPHERE_RINGS + 1)
        profile = [(float(SPHERE_RADIUS * np.sin(p)), float(-SPHERE_RADIUS * np.cos(p))) for p in phi]
        profile[0] = (0.0, -SPHERE_RADIUS)
        profile[-1] = (0.0, SPHERE_RADIUS)
        visual = _lathe(profile, N_AROUND_SMOOTH)
        pieces = [CollisionPiece("sphere", visual.vertices, (SPHERE_RADIUS,))]
        extent = np.full(3, 2 * SPHERE_RADIUS)
    elif name == "cylinder":
        h2 = 0.5 * CYLINDER_HEIGHT
        profile = [(0.0, -h2), (CYLINDER_RADIUS, -h2), (CYLINDER_RADIUS, h2), (0.0, h2)]
        visual = _lathe(profile, N_AROUND_SMOOTH)
        pieces = [CollisionPiece("cylinder", visual.vertices, (CYLINDER_RADIUS, CYLINDER_HEIGHT))]
        extent = np.array([2 * CYLINDER_RADIUS, 2 * CYLINDER_RADIUS, CYLINDER_HEIGHT])
    elif name == "cuboid":
        visual = _box_mesh(CUBOID_SIZE)
        pieces = [CollisionPiece("box", visual.vertices, tuple(CUBOID_SIZE))]
        extent = np.array(CUBOID_SIZE)
    elif name == "glass":
        visual, pieces = _cup(GLASS_TOP_RADIUS, GLASS_BOTTOM_RADIUS, GLASS_HEIGHT, GLASS_WALL, GLASS_BASE)
        extent = np.array([2 * GLASS_TOP_RADIUS, 2 * GLASS_TOP_RADIUS, GLASS_HEIGHT])
    elif name == "mug":
        body, pieces = _cup(MUG_RADIUS, MUG_RADIUS, MUG_HEIGHT, MUG_WALL, MUG_BASE)
        rings = _tube_rings(N_HANDLE_SEGMENTS, N_HANDLE_SIDES)
        visual = _merge([body, _tube_mesh(rings)])
        pieces += [CollisionPiece("mesh", np.concatenate([rings[i], rings[i + 1]])) for i in range(len(rings) - 1)]
        hi = np.max(np.concatenate(rings), axis=0)
        extent = np.array([MUG_RADIUS + max(MUG_RADIUS, float(hi[0])), 2 * MUG_RADIUS, MUG_HEIGHT])
    else:  # star_prism
        poly = _star_polygon()
        h2 = 0.5 * STAR_HEIGHT
        visual = _prism(poly, -h2, h2)
        inner = poly[1::2]
        pieces = [CollisionPiece("mesh", np.concatenate([np.column_stack([inner, np.full(5, z)]) for z in (-h2, h2)]))]
        for k in range(5):
            tri = np.array([poly[(2 * k - 1) % 10], poly[2 * k], poly[2 * k + 1]])
            prism = np.concatenate([np.column_stack([tri, np.full(3, z)]) for z in (-h2, h2)])
            pieces.append(CollisionPiece("mesh", prism))
        extent = np.array(
            [STAR_OUTER_RADIUS * (1 + np.cos(np.pi / 5)), 2 * STAR_OUTER_RADIUS * np.sin(2 * np.pi / 5), STAR_HEIGHT]
        )
    return PrimitiveSpec(name=name, visual=visual, pieces=pieces, mass=mass, extent=extent)


# --- mass properties ---------------------------------------------------------------------------------------


def mass_properties(pieces: list[CollisionPiece], mass: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume, centre of mass and inertia of a uniform solid made of convex pieces.

    Each piece is the convex hull of its ``points``; overlaps between pieces are counted twice (the pieces
    built here only touch).

    Args:
        pieces: convex pieces, object frame, metres.
        mass: total mass, kg.

    Returns:
        (volume m³, com (3,) m, inertia (3, 3) kg·m² about the com, object-frame axes).
    """
    vol = 0.0
    first = np.zeros(3)
    second = np.zeros((3, 3))
    for piece in pieces:
        hull = ConvexHull(piece.points)
        p0 = piece.points[hull.vertices].mean(axis=0)
        tri = piece.points[hull.simplices]  # (T, 3, 3)
        tets = np.concatenate([np.broadcast_to(p0, (len(tri), 1, 3)), tri], axis=1)  # (T, 4, 3)
        v = np.abs(np.linalg.det(tets[:, 1:] - tets[:, :1])) / 6.0
        s = tets.sum(axis=1)
        vol += float(v.sum())
        first += (v[:, None] * s / 4.0).sum(axis=0)
        outer = np.einsum("tki,tkj->tij", tets, tets) + np.einsum("ti,tj->tij", s, s)
        second += (v[:, None, None] / 20.0 * outer).sum(axis=0)
    rho = mass / vol
    com = first / vol
    cov = rho * second - mass * np.outer(com, com)
    inertia = np.trace(cov) * np.eye(3) - cov
    return vol, com, inertia


# --- writing ------------------------------------------------------------------------------------------------


def _fmt(x: float) -> str:
    s = f"{x:.6f}"
    return "0.000000" if s == "-0.000000" else s


def _obj_text(mesh: Mesh, header: str) -> str:
    lines = [f"# {header}", "# generated by rtg.sim.primitives (scripts/make_primitives.py); units: metres"]
    lines += [f"v {_fmt(a)} {_fmt(b)} {_fmt(c)}" for a, b, c in mesh.vertices]
    normals = mesh.face_normals()
    lines += [f"vn {_fmt(a)} {_fmt(b)} {_fmt(c)}" for a, b, c in normals]
    lines += [f"f {a + 1}//{k + 1} {b + 1}//{k + 1} {c + 1}//{k + 1}" for k, (a, b, c) in enumerate(mesh.faces)]
    return "\n".join(lines) + "\n"


def _hull_mesh(points: np.ndarray) -> Mesh:
    hull = ConvexHull(points)
    used = np.unique(hull.simplices)
    remap = -np.ones(len(points), dtype=np.int64)
    remap[used] = np.arange(len(used))
    verts = points[used]
    faces = remap[hull.simplices]
    centre = verts.mean(axis=0)
    tri = verts[faces]
    outward = tri.mean(axis=1) - centre
    return Mesh(verts, _orient_faces(verts, faces, outward))


def _write_atomic(path: Path, text: str) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="\n") as fh:
        fh.write(text)


def _geometry_xml(piece: CollisionPiece, filename: str | None) -> str:
    if piece.kind == "mesh":
        return f'<mesh filename="{filename}" scale="1 1 1"/>'
    if piece.kind == "sphere":
        return f'<sphere radius="{_fmt(piece.size[0])}"/>'
    if piece.kind == "cylinder":
        return f'<cylinder radius="{_fmt(piece.size[0])}" length="{_fmt(piece.size[1])}"/>'
    if piece.kind == "box":
        return f'<box size="{" ".join(_fmt(s) for s in piece.size)}"/>'
    raise ConfigError(f"collision piece kind: expected mesh, sphere, cylinder or box, found {piece.kind!r}")


def write_primitive(spec: PrimitiveSpec, out_dir: Path) -> Path:
    """Write one primitive's OBJ files and URDF into ``out_dir/<name>/``.

    Args:
        spec: from :func:`build_primitive`.
        out_dir: the primitives folder (created if needed).

    Returns:
        Path of the URDF written.
    """
    folder = Path(out_dir) / spec.name
    name = spec.name
    _write_atomic(folder / f"{name}.obj", _obj_text(spec.visual, f"{name}: visual mesh"))
    _, com, inertia = mass_properties(spec.pieces, spec.mass)
    collisions = []
    for k, piece in enumerate(spec.pieces):
        filename = None
        if piece.kind == "mesh":
            filename = f"{name}_c{k:02d}.obj"
            _write_atomic(folder / filename, _obj_text(_hull_mesh(piece.points), f"{name}: convex collision piece {k}"))
        collisions.append(
            "    <collision>\n"
            '      <origin rpy="0 0 0" xyz="0 0 0"/>\n'
            f"      <geometry>{_geometry_xml(piece, filename)}</geometry>\n"
            "    </collision>"
        )
    i = np.where(np.abs(inertia) < 1e-9 * np.trace(inertia), 0.0, inertia)  # exact zeros, not round-off
    com = np.where(np.abs(com) < 1e-9, 0.0, com)
    urdf = "\n".join(
        [
            '<?xml version="1.0"?>',
            f"<!-- {name}: generated by rtg.sim.primitives (scripts/make_primitives.py); units: metres, kg -->",
            f'<robot name="{name}">',
            f'  <link name="{name}">',
            "    <contact>",
            f'      <lateral_friction value="{_fmt(spec.friction)}"/>',
            f'      <rolling_friction value="{_fmt(ROLLING_FRICTION)}"/>',
            f'      <spinning_friction value="{_fmt(SPINNING_FRICTION)}"/>',
            "    </contact>",
            "    <inertial>",
            f'      <origin rpy="0 0 0" xyz="{_fmt(com[0])} {_fmt(com[1])} {_fmt(com[2])}"/>',
            f'      <mass value="{_fmt(spec.mass)}"/>',
            f'      <inertia ixx="{i[0, 0]:.6e}" ixy="{i[0, 1]:.6e}" ixz="{i[0, 2]:.6e}" '
            f'iyy="{i[1, 1]:.6e}" iyz="{i[1, 2]:.6e}" izz="{i[2, 2]:.6e}"/>',
            "    </inertial>",
            "    <visual>",
            '      <origin rpy="0 0 0" xyz="0 0 0"/>',
            f'      <geometry><mesh filename="{name}.obj" scale="1 1 1"/></geometry>',
            '      <material name="default"><color rgba="0.9 0.1 0.1 1"/></material>',
            "    </visual>",
            *collisions,
            "  </link>",
            "</robot>",
            "",
        ]
    )
    urdf_path = folder / f"{name}.urdf"
    _write_atomic(urdf_path, urdf)
    return urdf_path


def default_primitives_dir() -> Path:
    """``data/objects/primitives`` (need not exist yet)."""
    return data_path("objects", "primitives", must_exist=False)


def generate_primitives(out_dir: Path | None = None, names: tuple[str, ...] = PRIMITIVE_NAMES) -> dict[str, Path]:
    """Generate the primitives' files.

    Args:
        out_dir: target folder; default ``data/objects/primitives``.
        names: which primitives (default all six).

    Returns:
        name -> URDF path.

    Raises:
        ConfigError: an unknown name.
    """
    root = Path(out_dir) if out_dir is not None else default_primitives_dir()
    return {n: write_primitive(build_primitive(n), root) for n in names}


def _shipped(name: str, *parts: str) -> Path:
    if name not in PRIMITIVE_NAMES:
        raise ConfigError(f"primitive name: expected one of {PRIMITIVE_NAMES}, found {name!r}")
    return data_path("objects", "primitives", name, *parts)


def primitive_dir(name: str) -> Path:
    """The shipped folder of one primitive (``data/objects/primitives/<name>``).

    Raises:
        ConfigError: unknown name.
        AssetError: the folder is missing (run ``scripts/make_primitives.py``).
    """
    return _shipped(name)


def primitive_urdf(name: str) -> Path:
    """The shipped URDF of one primitive: ``data/objects/primitives/<name>/<name>.urdf``.

    Raises:
        ConfigError: unknown name.
        AssetError: the file is missing (run ``scripts/make_primitives.py``).
    """
    return _shipped(name, f"{name}.urdf")
