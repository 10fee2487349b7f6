"""The planned camera-frame pose, moved to the world frame and executed on the simulated Panda, lifts the
target (``rtg.pipeline.execute_grasp``); the same execution 8 cm off the object lifts nothing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rtg.planning import plan

SCENE_SEED = 3  # two visible objects of different colours (the planning tests' scene)


def _execute(world, position: np.ndarray, quat_world: np.ndarray, body: int):
    from rtg.pipeline.execute import choose_jaw_orientation, execute_grasp, pregrasp_position

    _, q_home = world.robot.tcp_pose()
    quat = choose_jaw_orientation(np.asarray(quat_world, float), q_home)
    pre = pregrasp_position(position, Rotation.from_quat(quat).as_matrix(), 0.10)
    world.robot.set_joints(world.robot.ik(pre, quat))
    return execute_grasp(world, position, quat, body)


@pytest.fixture
def world():
    from rtg.sim import SimConfig, World

    w = World(SimConfig(num_objects=2, object_split="test"))
    try:
        yield w
    finally:
        w.close()


@pytest.fixture
def grasp_model():
    """The shipped checkpoint: the execution test is about the real network's grasp."""
    from rtg.grasp_net.quality import QualityModel

    return QualityModel.load()


def test_planned_pose_lifts_the_target(world, grasp_model) -> None:
    obs = world.reset(seed=SCENE_SEED)
    res = plan(obs.depth, obs.K, obs.rgb, model=grasp_model, search="cem", budget=60, rng=0)
    assert res.ok, res.reason
    tid = int(obs.seg[int(round(res.grasp.v)), int(round(res.grasp.u))])
    assert tid >= 0
    pose_world = res.pose_camera.transformed(obs.T_world_cam, frame="world")
    # the camera-frame approach (optical axis) seen from the world: pointing down, within the camera tilt
    tilt = np.degrees(np.arccos(-pose_world.rotation[2, 2]))
    assert tilt < 30.0
    ex = _execute(world, np.asarray(pose_world.position), np.asarray(pose_world.quaternion), world.object_ids[tid])
    assert ex.grasped, ex
    assert ex.closed_width > 0.005  # closed on the object, not on air

    # negative control: the same pose shifted 8 cm sideways along the jaw-normal onto the empty table
    obs = world.reset(seed=SCENE_SEED)
    shift = np.asarray(pose_world.rotation[:, 0], float)
    shift[2] = 0.0
    shift *= 0.08 / np.linalg.norm(shift)
    for sign in (1.0, -1.0):
        p = np.asarray(pose_world.position) + sign * shift
        # keep the shifted point off every object (ground truth: 3 cm clear of each object's AABB)
        clear = all(not (o.aabb_min[0] - 0.03 < p[0] < o.aabb_max[0] + 0.03
                         and o.aabb_min[1] - 0.03 < p[1] < o.aabb_max[1] + 0.03) for o in obs.objects)
        if clear:
            break
    else:
        pytest.fail("no clear table point 8 cm beside the grasp for the negative control")
    ex_off = _execute(world, p, np.asarray(pose_world.quaternion), world.object_ids[tid])
    assert not ex_off.grasped
