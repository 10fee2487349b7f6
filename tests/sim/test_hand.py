"""The free-floating Panda hand: lifts a box it closes around, fails on a grasp beside it."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import ConfigError
from rtg.sim import SimConfig, World
from rtg.sim.config import CameraConfig
from rtg.sim.hand import PARK_POSITION, FloatingHand, HandConfig

BOX_HALF = (0.02, 0.02, 0.03)
BOX_XY = (0.55, 0.0)
# Top-down grasp: approach (TCP z) = world −z; jaw (TCP y) along world y; x = y × z.
TOP_DOWN = np.column_stack([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])


@pytest.fixture(scope="module")
def scene():
    world = World(SimConfig(num_objects=0, with_robot=False, camera=CameraConfig(width=8, height=8)))
    world.reset(0)
    c = world.client
    col = c.createCollisionShape(c.GEOM_BOX, halfExtents=list(BOX_HALF))
    box = c.createMultiBody(0.1, col, -1, [BOX_XY[0], BOX_XY[1], world.table_height + BOX_HALF[2]])
    c.changeDynamics(box, -1, lateralFriction=0.8, spinningFriction=0.001)
    for _ in range(60):
        c.stepSimulation()
    hand = FloatingHand(c)
    state = c.saveState()
    yield world, box, hand, state
    world.close()


def _box_z(world, box) -> float:
    return float(world.client.getBasePositionAndOrientation(box)[0][2])


def test_hand_geometry_matches_tcp_frame(scene):
    world, box, hand, state = scene
    world.client.restoreState(state)
    p = np.array([0.3, 0.2, 0.9])
    hand.place(TOP_DOWN, p)
    np.testing.assert_allclose(hand.tcp_position(), p, atol=1e-9)
    # Finger +y of the TCP frame = world +y here; its inner face is at y = +opening/2.
    lo, hi = world.client.getAABB(hand.body_id, 0)
    assert lo[1] == pytest.approx(p[1] + 0.04, abs=1e-3)
    assert hand.opening() == pytest.approx(0.08, abs=1e-6)
    hand.place(np.eye(3), np.asarray(PARK_POSITION))


@pytest.mark.parametrize("jaw_along_x", [False, True])
def test_hand_lifts_box_it_is_placed_around(scene, jaw_along_x):
    world, box, hand, state = scene
    world.client.restoreState(state)
    z0 = _box_z(world, box)
    R = TOP_DOWN if not jaw_along_x else np.column_stack([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    top = world.table_height + 2 * BOX_HALF[2]
    p = np.array([BOX_XY[0], BOX_XY[1], top - 0.02])  # fingertips 2 cm below the top face
    assert hand.try_grasp(R, p, box)
    world.client.restoreState(state)
    assert _box_z(world, box) == pytest.approx(z0, abs=1e-6)


def test_hand_fails_off_the_object(scene):
    world, box, hand, state = scene
    world.client.restoreState(state)
    top = world.table_height + 2 * BOX_HALF[2]
    # 8 cm beside the box: the jaws close on nothing.
    p = np.array([BOX_XY[0], BOX_XY[1] + 0.09, top - 0.02])
    assert not hand.try_grasp(TOP_DOWN, p, box)
    # 3.5 cm off centre: the −y finger comes down on the box's top face, the grasp pose is never reached.
    p = np.array([BOX_XY[0] + 0.0, BOX_XY[1] + 0.035, top - 0.02])
    assert not hand.try_grasp(TOP_DOWN, p, box)


def test_hand_config_validation():
    with pytest.raises(ConfigError, match="grip_force"):
        HandConfig(grip_force=0.0)
    with pytest.raises(ConfigError, match="close_steps"):
        HandConfig(close_steps=0)
