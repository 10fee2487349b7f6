"""The benchmark's contact-normal models against the hand's close-and-lift (rtg.bench.bo_physics)."""

from __future__ import annotations

import pytest

from rtg.errors import ConfigError

pytest.importorskip("pybullet")


def test_physics_check_on_the_sphere() -> None:
    from rtg.bench.bo_physics import physics_check

    rep = physics_check(["sphere"], grid=5, normal_models=["patch", "crease"])
    e = rep["objects"]["sphere"]
    assert e["grasps"] == 25 and 0 < e["lifted"] < 25  # the centre holds, the box's corners miss the sphere
    assert max(abs(v) for v in e["settled_shift_m"]) < 1e-3 and e["settled_rotation_deg"] < 0.5
    patch, crease = e["models"]["patch"], e["models"]["crease"]
    assert patch == crease  # smooth: the models are value for value equal
    assert 0 < patch["force_closure"] <= 25 and 0.0 <= patch["agreement"] <= 1.0
    assert patch["agreement"] == pytest.approx(
        1.0 - (patch["lifted_not_force_closure"] + patch["force_closure_not_lifted"]) / 25)
    assert 1 <= patch["top20"]["grasps"] and patch["top20"]["lifted"] == patch["top20"]["grasps"]
    assert patch["top10"]["grasps"] <= patch["top20"]["grasps"]
    assert e["top20_overlap"] == {"patch|crease": patch["top20"]["grasps"]}


def test_physics_check_bad_input() -> None:
    from rtg.bench.bo_physics import physics_check

    with pytest.raises(ConfigError, match="normal_models"):
        physics_check(["sphere"], grid=3, normal_models=["mean"])
    with pytest.raises(ConfigError, match="objects"):
        physics_check(["teapot"], grid=3)
    with pytest.raises(ConfigError, match="grid"):
        physics_check(["sphere"], grid=1)


def test_physics_check_moves_grasps_by_the_settling_only() -> None:
    # The mug's centre of mass sits 11 mm below its URDF frame and 1.7 mm towards the handle; PyBullet reports
    # base poses at the centre of mass, so only the change while settling may move the grasps: its pieces'
    # collision margins pad the bounding box (where the plane starts) by 3 mm, and nothing moves it sideways.
    from rtg.bench.bo_physics import physics_check

    e = physics_check(["mug"], grid=2, normal_models=["patch"])["objects"]["mug"]
    dx, dy, dz = e["settled_shift_m"]
    assert abs(dx) < 2e-4 and abs(dy) < 2e-4 and -0.005 < dz <= 0.0
    assert e["settled_rotation_deg"] < 0.5


def test_lift_does_not_depend_on_the_order_of_the_trials() -> None:
    """Every trial restores the saved state; a grasp's outcome must not depend on the trials before it (PyBullet's
    restoreState keeps some solver and contact caches: the Barrett benchmark loads a fresh hand per trial)."""
    import numpy as np

    from rtg.bench.bo import PrimitiveGraspProblem
    from rtg.bench.bo_physics import _lift_grid

    p = PrimitiveGraspProblem("mug", 2)
    try:
        b = np.asarray(p.bounds)
        axes = [np.linspace(b[i, 0], b[i, 1], 5) for i in range(2)]
        G = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
        R, P = p.poses(G)
    finally:
        p.close()
    forward, _ = _lift_grid("mug", R, P)
    perm = np.random.default_rng(0).permutation(len(P))
    shuffled, _ = _lift_grid("mug", R[perm], P[perm])
    back = np.empty_like(shuffled)
    back[perm] = shuffled
    assert 0 < forward.sum() < len(P)
    np.testing.assert_array_equal(back, forward)
