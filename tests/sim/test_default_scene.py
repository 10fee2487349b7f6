"""The default ("tabletop") scene is byte-for-byte what it was before the realistic scene was added.

The reference digests were computed from ``SimConfig()`` (and a small noisy camera) on main at a6a8961, before
``SimConfig.scene`` existed: the shipped model's training data and every published figure use this scene, so
adding scene kinds must not move a single pixel of it.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from rtg.sim import CameraConfig, SimConfig, World

#: sha256 (first 16 hex digits) of rgb, depth, seg, K and T_world_cam, in that order.
REFERENCE = {
    ("default", 0): "677a86ba823d91df",
    ("default", 1): "112412cde0174f88",
    ("small_noisy", 0): "b7c354de5a53c720",
}

CONFIGS = {
    "default": SimConfig(),
    "small_noisy": SimConfig(num_objects=2, camera=CameraConfig(width=64, height=48, fy=52.5, depth_noise_std=0.002)),
}


def digest(obs) -> str:
    m = hashlib.sha256()
    for a in (obs.rgb, obs.depth, obs.seg, obs.K, obs.T_world_cam):
        m.update(np.ascontiguousarray(a).tobytes())
    return m.hexdigest()[:16]


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_default_scene_images_unchanged(name):
    seeds = sorted(s for n, s in REFERENCE if n == name)
    with World(CONFIGS[name]) as world:
        for seed in seeds:
            assert digest(world.reset(seed)) == REFERENCE[(name, seed)], (name, seed)


def test_default_scene_is_tabletop():
    assert SimConfig().scene == "tabletop"
