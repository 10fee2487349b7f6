"""Tests for rtg.grasp.contacts against closed-form ray/sphere and ray/box intersections."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient
from scipy.spatial.transform import Rotation

from rtg.errors import GraspError, InputError
from rtg.grasp.contacts import (
    CREASE_ANGLE,
    NORMAL_MODELS,
    Contacts,
    find_contacts,
    find_contacts_batch,
    gripper_collides,
    pad_ray_offsets,
)
from rtg.grasp.types import FINGER_LENGTH, FINGER_TIP_Z, GripperPose
from rtg.testing.pybullet_scenes import BOX_C, BOX_HALF, SPHERE_C, SPHERE_R, TABLE_TOP, WIDE_C, Scene

TOP_DOWN = [1.0, 0.0, 0.0, 0.0]  # approach -z, jaws along world y (up to sign)


def _analytic_sphere_contacts(pose: GripperPose, w: float = 0.08, tol: float = 0.002) -> np.ndarray:
    """Patch centroids of the pad rays against the sphere, by the closed-form ray/sphere intersection."""
    R, p = pose.rotation, pose.position
    c_local = R.T @ (np.asarray(SPHERE_C) - p)
    out = []
    for sign in (1.0, -1.0):
        hits, dists = [], []
        for ox, oz in pad_ray_offsets(3):
            o = np.array([ox, sign * w / 2, oz])
            d = np.array([0.0, -sign, 0.0])
            oc = o - c_local
            b = oc @ d
            disc = b * b - (oc @ oc - SPHERE_R**2)
            if disc < 0:
                continue
            t = -b - np.sqrt(disc)
            if 0 < t <= w:
                hits.append(o + t * d)
                dists.append(t)
        dists = np.array(dists)
        patch = np.array(hits)[dists <= dists.min() + tol + 1e-12]
        out.append(R @ patch.mean(axis=0) + p)
    return np.array(out)


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.01, 0.0, 0.005), (0.0, 0.005, -0.004)])
def test_sphere_contacts_match_closed_form(scene: Scene, offset: tuple) -> None:
    pose = GripperPose(np.add(SPHERE_C, offset), TOP_DOWN)
    # First touch only: the ray nearest the sphere's centre line (Bullet's sphere ray test is exact to
    # ~0.3 mm at grazing incidence, better near normal incidence).
    first = find_contacts(scene.client, scene.sphere, pose, contact_tolerance=0.0)
    assert first is not None
    np.testing.assert_allclose(first.points, _analytic_sphere_contacts(pose, tol=0.0), atol=1e-4)
    # With the 2 mm pad compliance the contact is a patch centroid; patch membership near the 2 mm border
    # can differ with Bullet's error, so compare loosely.
    ct = find_contacts(scene.client, scene.sphere, pose)
    assert ct is not None
    np.testing.assert_allclose(ct.points, _analytic_sphere_contacts(pose), atol=3e-3)
    # Normals point into the sphere: towards its centre, within the patch-averaging spread.
    to_c = np.asarray(SPHERE_C) - ct.points
    to_c /= np.linalg.norm(to_c, axis=1, keepdims=True)
    assert np.all(np.sum(ct.normals * to_c, axis=1) > 0.99)
    np.testing.assert_allclose(np.linalg.norm(ct.normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(ct.center, SPHERE_C, atol=1e-12)
    # Row 0 is the +y finger.
    assert (ct.points[0] - pose.position) @ pose.jaw_axis > 0 > (ct.points[1] - pose.position) @ pose.jaw_axis


def test_box_face_contacts_are_the_pad_centres(scene: Scene) -> None:
    pose = GripperPose(BOX_C, TOP_DOWN)
    ct = find_contacts(scene.client, scene.box, pose)
    assert ct is not None
    y = pose.jaw_axis
    pad_centre = pose.position + pose.approach * (FINGER_TIP_Z - 0.009)
    for i, s in enumerate((1.0, -1.0)):
        expected = pad_centre + s * y * BOX_HALF[1]
        np.testing.assert_allclose(ct.points[i], expected, atol=1e-4)
        np.testing.assert_allclose(ct.normals[i], -s * y, atol=1e-6)
    np.testing.assert_allclose(ct.approach, pose.approach, atol=1e-12)


def test_misses_return_none(scene: Scene) -> None:
    c = scene.client
    assert find_contacts(c, scene.box, GripperPose(np.add(BOX_C, [0.0, 0.0, 0.2]), TOP_DOWN)) is None
    # Off to the side along x: the jaws close past the box.
    assert find_contacts(c, scene.box, GripperPose(np.add(BOX_C, [0.04, 0.0, 0.0]), TOP_DOWN)) is None
    # The wide box (10 cm) is wider than the opening: the fingers start inside it.
    assert find_contacts(c, scene.wide, GripperPose(WIDE_C, TOP_DOWN)) is None
    # Jaws around the sphere but asked about the box.
    assert find_contacts(c, scene.box, GripperPose(SPHERE_C, TOP_DOWN)) is None


def test_batch_matches_single_calls(scene: Scene) -> None:
    rng = np.random.default_rng(0)
    rots = Rotation.from_rotvec(rng.normal(0, 0.3, (40, 3))).as_matrix() @ GripperPose(BOX_C, TOP_DOWN).rotation
    pos = np.asarray(BOX_C) + rng.normal(0, 0.01, (40, 3))
    batch = find_contacts_batch(scene.client, scene.box, rots, pos)
    n_found = 0
    for R, p, b in zip(rots, pos, batch):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        single = find_contacts(scene.client, scene.box, GripperPose.from_transform(T))
        assert (single is None) == (b is None)
        if b is not None:
            n_found += 1
            np.testing.assert_allclose(b.points, single.points, atol=1e-12)
            np.testing.assert_allclose(b.normals, single.normals, atol=1e-12)
    assert n_found > 10


def test_gripper_collides_with_table_exactly_when_the_tips_reach_it(scene: Scene) -> None:
    c = scene.client
    xy = np.array([0.0, 2.0])  # over the table, away from the objects
    # Top-down: fingertips at TCP z − FINGER_TIP_Z.
    above = GripperPose([*xy, TABLE_TOP + FINGER_TIP_Z + 0.002], TOP_DOWN)
    below = GripperPose([*xy, TABLE_TOP + FINGER_TIP_Z - 0.002], TOP_DOWN)
    assert not gripper_collides(c, above, [scene.table])
    assert gripper_collides(c, below, [scene.table])
    assert gripper_collides(c, above, [scene.table], margin=0.004)


def test_gripper_collides_with_objects(scene: Scene) -> None:
    c = scene.client
    bodies = [scene.sphere, scene.box, scene.wide, scene.table]
    assert not gripper_collides(c, GripperPose(BOX_C, TOP_DOWN), bodies)  # 5 cm box in an 8 cm opening
    assert gripper_collides(c, GripperPose(WIDE_C, TOP_DOWN), bodies)  # 10 cm box hits the fingers
    # Grasping too deep: the palm's lower face, FINGER_LENGTH − FINGER_TIP_Z above the TCP, enters the box top.
    palm_above_tcp = FINGER_LENGTH - FINGER_TIP_Z
    box_top = BOX_C[2] + BOX_HALF[2]
    deep = GripperPose([BOX_C[0], BOX_C[1], box_top - palm_above_tcp - 0.002], TOP_DOWN)
    shallow = GripperPose([BOX_C[0], BOX_C[1], box_top - palm_above_tcp + 0.002], TOP_DOWN)
    assert gripper_collides(c, deep, bodies)
    assert not gripper_collides(c, shallow, bodies)
    # Jaws rotated 90°: the 4 cm x-side of the box fits between the fingers too.
    q = Rotation.from_euler("z", 90, degrees=True) * Rotation.from_quat(TOP_DOWN)
    assert not gripper_collides(c, GripperPose(BOX_C, q.as_quat()), bodies)
    assert c.getNumBodies() == 4  # nothing left behind


def test_contacts_validation_and_transform() -> None:
    with pytest.raises(InputError):
        Contacts(np.zeros((3, 3)), np.ones((2, 3)), np.zeros(3))
    with pytest.raises(InputError):
        Contacts(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(3))
    ct = Contacts([[0, -0.02, 0], [0, 0.02, 0]], [[0, 2.0, 0], [0, -1, 0]], [0, 0, 0], approach=[0, 0, 3.0])
    np.testing.assert_allclose(ct.normals[0], [0, 1, 0])
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    T[:3, 3] = [1, 2, 3]
    moved = ct.transformed(T)
    np.testing.assert_allclose(moved.points[0], [1, 2, 3 - 0.02], atol=1e-12)
    np.testing.assert_allclose(moved.approach, [0, -1, 0], atol=1e-12)


def test_bad_arguments(scene: Scene) -> None:
    cam_pose = GripperPose([0, 0, 0.5], TOP_DOWN, frame="camera")
    with pytest.raises(GraspError, match="world"):
        find_contacts(scene.client, scene.box, cam_pose)
    with pytest.raises(GraspError, match="world"):
        gripper_collides(scene.client, cam_pose, [scene.box])
    with pytest.raises(GraspError, match="body"):
        find_contacts(scene.client, 999, GripperPose(BOX_C, TOP_DOWN))
    with pytest.raises(InputError, match="open_width"):
        find_contacts(scene.client, scene.box, GripperPose(BOX_C, TOP_DOWN), open_width=0.2)
    with pytest.raises(InputError, match="normal_model"):
        find_contacts(scene.client, scene.box, GripperPose(BOX_C, TOP_DOWN), normal_model="mean")
    with pytest.raises(InputError, match="crease_angle"):
        find_contacts(scene.client, scene.box, GripperPose(BOX_C, TOP_DOWN), normal_model="crease", crease_angle=90.0)


@contextmanager
def _yawed_box(half: tuple[float, float, float], yaw_deg: float,
               position: tuple[float, float, float]) -> Iterator[tuple[BulletClient, int]]:
    """A fresh DIRECT client holding one box rotated about z (its own client: the shared scene stays as is)."""
    client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        q = Rotation.from_euler("z", yaw_deg, degrees=True).as_quat()
        body = client.createMultiBody(0.1, client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half),
                                      basePosition=position, baseOrientation=q.tolist())
        yield client, body
    finally:
        client.disconnect()


def test_pad_model_takes_the_pad_normal_on_an_edge_inside_the_pad() -> None:
    # A square prism turned 45° about z, 3 mm off the pad centre along the pad width: each pad meets a vertical
    # edge between two of its rays. The rays land on one face (normal 45° from the jaw); a rigid flat pad
    # pressing on an edge pushes along its own normal.
    with _yawed_box((0.015, 0.015, 0.03), 45.0, (0.003, 0.0, 0.5)) as (client, body):
        pose = GripperPose([0.0, 0.0, 0.5], TOP_DOWN)
        patch = find_contacts(client, body, pose, normal_model="patch")
        pad = find_contacts(client, body, pose, normal_model="pad")
        assert patch is not None and pad is not None
        y = pose.jaw_axis
        np.testing.assert_allclose(np.abs(patch.normals @ y), np.cos(np.pi / 4), atol=1e-6)
        np.testing.assert_allclose(pad.normals, [-y, y], atol=1e-12)
        np.testing.assert_allclose(pad.points, patch.points, atol=1e-12)


def test_pad_model_keeps_the_face_normal_where_the_rim_touches() -> None:
    # A long box turned 10° about z: its faces are slanted across the whole pad, the pad's rim touches first,
    # and both models give the face normal.
    with _yawed_box((0.06, 0.02, 0.03), 10.0, (0.0, 0.0, 0.5)) as (client, body):
        pose = GripperPose([0.0, 0.0, 0.5], TOP_DOWN)
        patch = find_contacts(client, body, pose, normal_model="patch", contact_tolerance=0.0)
        pad = find_contacts(client, body, pose, normal_model="pad", contact_tolerance=0.0)
        assert patch is not None and pad is not None
        face_y = Rotation.from_euler("z", 10.0, degrees=True).apply([0.0, 1.0, 0.0])
        np.testing.assert_allclose(np.abs(pad.normals @ face_y), 1.0, atol=1e-6)
        np.testing.assert_allclose(pad.normals, patch.normals, atol=1e-12)


@pytest.mark.parametrize("dx, inside", [(0.005, True), (0.025, False)])
def test_pad_model_on_a_sphere(scene: Scene, dx: float, inside: bool) -> None:
    # The sphere's tangent point with the pad plane lies 5 mm from the pad centre (inside the 2 cm pad) or
    # 25 mm (outside it: the pad's rim touches the sphere's side).
    pose = GripperPose(np.add(SPHERE_C, (dx, 0.0, 0.0)), TOP_DOWN)
    patch = find_contacts(scene.client, scene.sphere, pose, normal_model="patch")
    pad = find_contacts(scene.client, scene.sphere, pose, normal_model="pad")
    assert patch is not None and pad is not None
    y = pose.jaw_axis
    if inside:
        np.testing.assert_allclose(pad.normals, [-y, y], atol=1e-12)
    else:
        np.testing.assert_allclose(pad.normals, patch.normals, atol=1e-12)
        to_c = np.asarray(SPHERE_C) - pad.points
        to_c /= np.linalg.norm(to_c, axis=1, keepdims=True)
        assert np.all(np.sum(pad.normals * to_c, axis=1) > 0.99)


def test_pad_model_with_one_ray_is_the_patch_model(scene: Scene) -> None:
    pose = GripperPose(np.add(SPHERE_C, (0.004, 0.0, 0.002)), TOP_DOWN)
    a = find_contacts(scene.client, scene.sphere, pose, pad_rays=1, normal_model="pad")
    b = find_contacts(scene.client, scene.sphere, pose, pad_rays=1, normal_model="patch")
    assert a is not None and b is not None
    np.testing.assert_allclose(a.normals, b.normals, atol=0)
    assert NORMAL_MODELS == ("patch", "pad", "crease")


def test_crease_model_is_pad_on_an_edge_and_patch_elsewhere(scene: Scene) -> None:
    # On the 45° edge inside the pad (the rays land on a face leaning 45° > CREASE_ANGLE away from the pad)
    # "crease" takes the pad's normal; on the sphere with its tangent point inside the pad (the first-touch
    # face within a few degrees of the pad) and on the slanted face touched by the pad's rim it is exactly
    # "patch", although "pad" takes the pad's normal on the sphere.
    assert 0.0 < CREASE_ANGLE < 45.0
    with _yawed_box((0.015, 0.015, 0.03), 45.0, (0.003, 0.0, 0.5)) as (client, body):
        pose = GripperPose([0.0, 0.0, 0.5], TOP_DOWN)
        pad = find_contacts(client, body, pose, normal_model="pad")
        crease = find_contacts(client, body, pose, normal_model="crease")
        assert pad is not None and crease is not None
        np.testing.assert_array_equal(crease.normals, pad.normals)
    with _yawed_box((0.06, 0.02, 0.03), 10.0, (0.0, 0.0, 0.5)) as (client, body):
        pose = GripperPose([0.0, 0.0, 0.5], TOP_DOWN)
        patch = find_contacts(client, body, pose, normal_model="patch", contact_tolerance=0.0)
        crease = find_contacts(client, body, pose, normal_model="crease", contact_tolerance=0.0)
        assert patch is not None and crease is not None
        np.testing.assert_array_equal(crease.normals, patch.normals)
    pose = GripperPose(np.add(SPHERE_C, (0.005, 0.0, 0.0)), TOP_DOWN)
    patch = find_contacts(scene.client, scene.sphere, pose, normal_model="patch")
    pad = find_contacts(scene.client, scene.sphere, pose, normal_model="pad")
    crease = find_contacts(scene.client, scene.sphere, pose, normal_model="crease")
    assert patch is not None and pad is not None and crease is not None
    np.testing.assert_array_equal(crease.normals, patch.normals)
    assert np.max(np.abs(pad.normals - patch.normals)) > 1e-3  # the sphere case tells the models apart
