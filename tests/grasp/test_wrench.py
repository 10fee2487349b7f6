"""rtg.grasp.WrenchModel: validation and the presets, field by field equal to the keyword values the call
sites used before the model existed."""

from __future__ import annotations

import dataclasses
import math

import pytest

from rtg.errors import ConfigError
from rtg.grasp.contacts import CREASE_ANGLE
from rtg.grasp.types import PANDA_MAX_WIDTH
from rtg.grasp.wrench import DEFAULT_TORSION_RADIUS, WrenchModel

# evaluate_grasp / evaluate_grasps / robust_ferrari_canny keyword defaults (and find_contacts_batch's crease angle)
OLD_EVALUATE_GRASP = {"n_samples": 10, "mu_mean": 0.5, "mu_std": 0.1, "trans_std": 0.0025, "rot_std": math.radians(3.0),
                      "torque_scale": None, "open_width": PANDA_MAX_WIDTH, "n_edges": 8, "soft_fingers": True,
                      "torsion_radius": DEFAULT_TORSION_RADIUS, "pad_rays": 3, "normal_model": "patch",
                      "crease_angle": 30.0}
# rtg.grasp_net.generate.label_grasps keyword defaults
OLD_LABEL_GRASPS = {**OLD_EVALUATE_GRASP, "n_samples": 8, "pad_rays": 2, "n_edges": 4}
# PrimitiveGraspProblem keyword defaults (mu=0.5, normal_model="crease", pad_rays=3, crease_angle=CREASE_ANGLE)
# and ferrari_canny's cone defaults (n_edges=8, soft fingers, DEFAULT_TORSION_RADIUS)
OLD_BENCHMARK = {**OLD_EVALUATE_GRASP, "normal_model": "crease"}


@pytest.mark.parametrize(("name", "old"), [("default", OLD_EVALUATE_GRASP), ("dataset", OLD_LABEL_GRASPS),
                                           ("benchmark", OLD_BENCHMARK)])
def test_presets_equal_the_old_call_sites(name: str, old: dict) -> None:
    assert dataclasses.asdict(WrenchModel.preset(name)) == old
    assert CREASE_ANGLE == 30.0


def test_generate_config_builds_its_wrench_model_from_its_fields() -> None:
    from rtg.grasp_net.generate import GenerateConfig

    # generate_shard passed robust_samples, mu_mean, mu_std, pad_rays, normal_model over label_grasps' defaults
    g = GenerateConfig(robust_samples=5, mu_mean=0.4, mu_std=0.05, pad_rays=3, normal_model="pad")
    assert dataclasses.asdict(g.wrench_model()) == {**OLD_LABEL_GRASPS, "n_samples": 5, "mu_mean": 0.4,
                                                    "mu_std": 0.05, "pad_rays": 3, "normal_model": "pad"}
    assert GenerateConfig().wrench_model() == WrenchModel.preset("dataset")


@pytest.mark.parametrize("change", [{"n_samples": 0}, {"n_edges": 2}, {"pad_rays": 0}, {"mu_mean": -0.1},
                                    {"mu_std": math.nan}, {"torque_scale": 0.0}, {"open_width": 0.2},
                                    {"soft_fingers": 1}, {"normal_model": "mean"}, {"crease_angle": 90.0},
                                    {"n_samples": True}])
def test_bad_fields_name_the_field(change: dict) -> None:
    (field,) = change
    with pytest.raises(ConfigError, match=f"WrenchModel.{field}"):
        WrenchModel(**change)


def test_unknown_preset_and_replace() -> None:
    with pytest.raises(ConfigError, match="preset"):
        WrenchModel.preset("nope")
    assert WrenchModel().replace(n_samples=3).n_samples == 3
    with pytest.raises(ConfigError):
        WrenchModel().replace(pad_rays=0)
