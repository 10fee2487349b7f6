"""Tests for rtg.sim.primitives: the six generated objects load, have their nominal size, are concave where
they should be (ray casts), stand upright when dropped, and are generated deterministically."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pybullet_data
import pytest
from pybullet_utils.bullet_client import BulletClient
from scipy.spatial import ConvexHull

from rtg.errors import ConfigError
from rtg.sim.primitives import (
    PRIMITIVE_FRICTION,
    PRIMITIVE_MASSES,
    PRIMITIVE_NAMES,
    build_primitive,
    generate_primitives,
    mass_properties,
    primitive_urdf,
)
from rtg.testing.raycast import ray_extent

# Nominal sizes from the task (metres), written out independently of the generator's constants.
MUG_HANDLE_REACH = 0.0325 - 0.00175 + 0.020 + 0.004  # wall mid-line + arc radius + tube radius
NOMINAL = {
    "sphere": (0.055, 0.055, 0.055),
    "glass": (0.065, 0.065, 0.10),
    "cylinder": (0.05, 0.05, 0.10),
    "mug": (0.0325 + MUG_HANDLE_REACH, 0.065, 0.08),
    "cuboid": (0.04, 0.06, 0.09),
    "star_prism": (0.035 * (1 + np.cos(np.pi / 5)), 2 * 0.035 * np.sin(2 * np.pi / 5), 0.05),
}
TOL = 0.003


def _load(client: BulletClient, name: str, pos=(0.0, 0.0, 1.0), yaw: float = 0.0) -> int:
    quat = client.getQuaternionFromEuler([0.0, 0.0, yaw])
    return client.loadURDF(str(primitive_urdf(name)), list(pos), quat)


@pytest.mark.parametrize("name", PRIMITIVE_NAMES)
def test_loads_with_mass_friction_and_nominal_size(client: BulletClient, name: str) -> None:
    body = _load(client, name)
    info = client.getDynamicsInfo(body, -1)
    assert info[0] == pytest.approx(PRIMITIVE_MASSES[name])
    assert 0.05 <= info[0] <= 0.25
    assert info[1] == pytest.approx(PRIMITIVE_FRICTION)
    # the surface that rays (and contacts) see: nominal size within 3 mm (PyBullet's margin is ~1 mm)
    ext = ray_extent(client, body, np.array([0.0, 0.0, 1.0]), half=0.08, n=41)
    np.testing.assert_allclose(ext[1] - ext[0], NOMINAL[name], atol=TOL)
    # PyBullet's AABB is a conservative bound: it contains that surface and adds at most ~4 mm a side
    lo, hi = map(np.array, client.getAABB(body))
    assert np.all(lo <= ext[0] + 1e-6) and np.all(hi >= ext[1] - 1e-6)
    np.testing.assert_array_less(hi - lo, np.array(NOMINAL[name]) + 0.0085)
    np.testing.assert_allclose(build_primitive(name).extent, NOMINAL[name], atol=1e-6)
    assert max(NOMINAL[name][:2]) <= 0.10
    assert min(NOMINAL[name][:2]) < 0.07  # graspable with the 8 cm Panda jaw


@pytest.mark.parametrize("name", ["glass", "mug"])
def test_cup_is_open_and_hollow(client: BulletClient, name: str) -> None:
    height = NOMINAL[name][2]
    body = _load(client, name)
    # straight down through the centre: the inner bottom, not the rim level (a convex hull would stop at the top)
    hit = client.rayTest([0.0, 0.0, 1.2], [0.0, 0.0, 0.8])[0]
    assert hit[0] == body
    z = hit[3][2] - 1.0
    assert -height / 2 < z < -height / 2 + 0.012, z
    # from the axis outwards at mid-height: nothing until the thin wall (also towards the mug's handle)
    for ang in np.linspace(0, 2 * np.pi, 7)[:-1]:
        d = np.array([np.cos(ang), np.sin(ang), 0.0])
        hit = client.rayTest([0.0, 0.0, 1.0], (np.array([0, 0, 1.0]) + 0.1 * d).tolist())[0]
        assert hit[0] == body
        r_hit = float(np.hypot(hit[3][0], hit[3][1]))
        r_out = 0.5 * (0.065 + 0.05) / 2 if name == "glass" else 0.0325
        assert r_out - 0.006 < r_hit < r_out - 0.001, (ang, r_hit)


def test_mug_has_a_hole_in_the_handle(client: BulletClient) -> None:
    body = _load(client, "mug")
    # a ray along y through the handle's opening (between wall and handle, at mid-height) passes through
    x = 0.0325 + 0.008
    hit = client.rayTest([x, 0.2, 1.0], [x, -0.2, 1.0])[0]
    assert hit[0] == -1
    # ... while one through the handle tube itself hits it
    x = 0.0325 - 0.00175 + 0.020
    hit = client.rayTest([x, 0.2, 1.0], [x, -0.2, 1.0])[0]
    assert hit[0] == body


def test_star_valleys_are_concave(client: BulletClient) -> None:
    body = _load(client, "star_prism")
    r_tip_chord = 0.035 * np.cos(np.pi / 5)  # where a convex hull would stop the ray
    for k in range(5):
        valley = np.pi / 5 + 2 * np.pi * k / 5
        d = np.array([np.cos(valley), np.sin(valley), 0.0])
        hit = client.rayTest((np.array([0, 0, 1.0]) + 0.2 * d).tolist(), [0.0, 0.0, 1.0])[0]
        assert hit[0] == body
        r_hit = float(np.hypot(hit[3][0], hit[3][1]))
        assert r_hit < r_tip_chord - 0.008
        assert r_hit == pytest.approx(0.016, abs=0.002)
        tip = 2 * np.pi * k / 5
        d = np.array([np.cos(tip), np.sin(tip), 0.0])
        hit = client.rayTest((np.array([0, 0, 1.0]) + 0.2 * d).tolist(), [0.0, 0.0, 1.0])[0]
        assert float(np.hypot(hit[3][0], hit[3][1])) == pytest.approx(0.035, abs=0.002)


@pytest.mark.parametrize("name", PRIMITIVE_NAMES)
def test_dropped_on_a_plane_settles_upright(client: BulletClient, name: str) -> None:
    client.setGravity(0, 0, -9.81)
    client.loadURDF(str(Path(pybullet_data.getDataPath()) / "plane.urdf"))
    body = _load(client, name, pos=(0.1, -0.05, NOMINAL[name][2] / 2 + 0.01), yaw=0.3)
    for _ in range(360):
        client.stepSimulation()
    p1, q1 = client.getBasePositionAndOrientation(body)
    for _ in range(240):
        client.stepSimulation()
    p2, q2 = client.getBasePositionAndOrientation(body)
    z_axis = np.array(client.getMatrixFromQuaternion(q2)).reshape(3, 3)[:, 2]
    assert np.degrees(np.arccos(np.clip(z_axis[2], -1, 1))) < 2.0
    assert np.hypot(p2[0] - 0.1, p2[1] + 0.05) < 0.003
    assert np.linalg.norm(np.subtract(p2, p1)) < 5e-4
    v, w = client.getBaseVelocity(body)
    assert np.linalg.norm(v) < 0.01 and np.linalg.norm(w) < 0.1
    # standing on its bottom: the lowest surface point is on the plane (within the ~1 mm margin)
    ext = ray_extent(client, body, np.array([p2[0], p2[1], NOMINAL[name][2] / 2]), half=0.08, n=41)
    assert abs(ext[0, 2]) < 0.0025
    assert ext[1, 2] == pytest.approx(NOMINAL[name][2], abs=TOL)


@pytest.mark.parametrize("name", PRIMITIVE_NAMES)
def test_visual_mesh_and_collision_pieces_agree(name: str) -> None:
    spec = build_primitive(name)
    vol_visual = spec.visual.signed_volume()
    vol_pieces = sum(ConvexHull(p.points).volume for p in spec.pieces)
    assert vol_visual > 0
    assert vol_pieces == pytest.approx(vol_visual, rel=0.02)
    # the visual mesh spans the nominal box
    span = spec.visual.vertices.max(0) - spec.visual.vertices.min(0)
    np.testing.assert_allclose(span, NOMINAL[name], atol=5e-4)
    # closed surface: every edge is shared by exactly two faces, in opposite directions
    f = spec.visual.faces
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    fwd = {tuple(e) for e in edges.tolist()}
    assert len(fwd) == len(edges)
    assert all((b, a) in fwd for a, b in fwd)


def test_mass_properties_match_closed_forms() -> None:
    box = build_primitive("cuboid")
    vol, com, inertia = mass_properties(box.pieces, 0.15)
    a, b, c = 0.04, 0.06, 0.09
    assert vol == pytest.approx(a * b * c, rel=1e-9)
    np.testing.assert_allclose(com, 0.0, atol=1e-12)
    ref = 0.15 / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(inertia, ref, rtol=1e-9, atol=1e-15)
    cyl = build_primitive("cylinder")
    _, _, inertia = mass_properties(cyl.pieces, 0.15)
    r, h = 0.025, 0.10
    ref = np.diag([0.15 * (3 * r * r + h * h) / 12, 0.15 * (3 * r * r + h * h) / 12, 0.15 * r * r / 2])
    np.testing.assert_allclose(inertia, ref, rtol=0.02, atol=1e-12)


def test_cup_centre_of_mass_is_low() -> None:
    for name in ("glass", "mug"):
        _, com, _ = mass_properties(build_primitive(name).pieces, 0.1)
        assert com[2] < -0.003  # thick bottom, open top (the glass widens upwards)


def test_generation_is_deterministic_and_matches_shipped_files(tmp_path: Path) -> None:
    a = generate_primitives(tmp_path / "a")
    b = generate_primitives(tmp_path / "b")
    total = 0
    for name in PRIMITIVE_NAMES:
        files_a = sorted(p.name for p in a[name].parent.iterdir())
        assert files_a == sorted(p.name for p in b[name].parent.iterdir())
        shipped = primitive_urdf(name).parent
        assert files_a == sorted(p.name for p in shipped.iterdir())
        for fn in files_a:
            ta = (a[name].parent / fn).read_bytes()
            assert ta == (b[name].parent / fn).read_bytes()
            ts = (shipped / fn).read_text()
            total += len(ts)
            # shipped copy equals a fresh one up to last-digit round-off across platforms
            num = re.compile(r"-?\d+\.\d+(?:e[-+]\d+)?")
            na = np.array([float(x) for x in num.findall(ta.decode())])
            ns = np.array([float(x) for x in num.findall(ts)])
            assert num.sub("#", ta.decode()) == num.sub("#", ts)
            np.testing.assert_allclose(na, ns, rtol=1e-5, atol=2e-6)
    assert total < 1_000_000


def test_unknown_name_raises() -> None:
    with pytest.raises(ConfigError, match="teapot"):
        primitive_urdf("teapot")
    with pytest.raises(ConfigError, match="teapot"):
        build_primitive("teapot")
