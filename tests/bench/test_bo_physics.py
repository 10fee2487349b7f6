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
