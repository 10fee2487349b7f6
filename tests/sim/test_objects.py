"""Tests for rtg.sim.objects: the splits, their one scale factor (90 % graspable), and bad input."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from pybullet_utils.bullet_client import BulletClient

from rtg.errors import AssetError, ConfigError, RtgError
from rtg.sim.objects import (
    GRASPABLE_WIDTH,
    ObjectAsset,
    list_assets,
    native_extent,
    random_urdfs_dir,
    size_report,
    split_scale,
    world_aabb,
)
from rtg.sim.primitives import PRIMITIVE_NAMES
from rtg.testing.raycast import ray_extent


def test_split_sizes_and_membership() -> None:
    train, test = list_assets("train"), list_assets("test")
    prims = list_assets("primitives")
    # 900 train folders minus the one defective asset (random_urdfs/168 has only NaN vertices)
    assert len(train) == 899
    assert len(test) == 100
    assert [a.name for a in prims] == [f"primitives/{n}" for n in PRIMITIVE_NAMES]
    assert all(not a.name.endswith("0") for a in train)
    assert all(a.name.endswith("0") for a in test)
    names = {a.name for a in train} | {a.name for a in test}
    assert len(names) == 999 and "random_urdfs/168" not in names
    for a in train + test + prims:
        assert a.urdf.is_file()
        assert 0.05 <= a.mass <= 0.25
        assert a.friction == pytest.approx(0.8)


def test_the_excluded_asset_really_is_empty() -> None:
    assert np.all(np.isnan(native_extent(random_urdfs_dir() / "168" / "168.urdf")))


@pytest.mark.parametrize("split", ["train", "test"])
def test_ninety_percent_graspable_with_one_scale(split: str) -> None:
    assets = list_assets(split)
    scales = {a.scale for a in assets}
    assert len(scales) == 1
    scale = scales.pop()
    assert 0.3 < scale < 1.0  # native ~10 cm blobs are shrunk
    w = np.array([a.graspable_width for a in assets])
    frac = float(np.mean(w < GRASPABLE_WIDTH))
    assert 0.88 <= frac <= 0.95, frac
    # before scaling far fewer were graspable
    assert float(np.mean(w / scale < GRASPABLE_WIDTH)) < 0.5
    # extent = native mesh AABB (URDF's own 0.015 mesh scale) x scale, recomputed independently
    for a in assets[:20]:
        lines = (a.urdf.parent / f"{a.urdf.stem}.obj").read_text().splitlines()
        v = np.array([[float(t) for t in line.split()[1:4]] for line in lines if line.startswith("v ")])
        np.testing.assert_allclose(a.extent, (v.max(0) - v.min(0)) * 0.015 * scale, rtol=1e-9)


def test_extent_matches_pybullet_at_the_given_scale(client: BulletClient) -> None:
    assets = list_assets("test")[::10] + list_assets("train")[::90]
    for a in assets:
        body = client.loadURDF(str(a.urdf), [0, 0, 1], globalScaling=a.scale)
        lo, hi = map(np.array, client.getAABB(body))
        # PyBullet's AABB adds its collision margins: 3 mm a side for these compound hulls
        np.testing.assert_allclose(hi - lo, np.array(a.extent) + 0.006, atol=5e-4)
        # the top of the object, seen by a dense grid of downward rays, is the AABB's top less the margin
        g = np.linspace(-0.06, 0.06, 49)
        xx, yy = np.meshgrid(g, g)
        starts = np.column_stack([xx.ravel() + 0.5 * (lo[0] + hi[0]), yy.ravel() + 0.5 * (lo[1] + hi[1]),
                                  np.full(xx.size, 1.5)])
        ends = starts.copy()
        ends[:, 2] = 0.5
        hits = [h for h in client.rayTestBatch(starts.tolist(), ends.tolist()) if h[0] == body]
        z_top = max(h[3][2] for h in hits)
        assert hi[2] - 0.0045 < z_top <= hi[2] - 0.002
        client.removeBody(body)


def test_primitives_have_their_size_at_scale_one() -> None:
    for a in list_assets("primitives"):
        assert a.scale == 1.0
        assert a.graspable_width < GRASPABLE_WIDTH
        assert max(a.extent) < 0.11


def test_deterministic_and_cached() -> None:
    a1 = list_assets("test")
    a2 = list_assets("test")
    assert a1 == a2 and a1 is not a2
    assert all(isinstance(a, ObjectAsset) for a in a1)
    with pytest.raises(AttributeError):
        a1[0].scale = 2.0  # type: ignore[misc]


def test_split_scale_closed_form() -> None:
    w = np.linspace(0.05, 0.15, 1001)
    s = split_scale(w)
    q90 = 0.05 + 0.9 * 0.10
    assert s == pytest.approx(0.07 / q90, abs=1e-3)
    assert s <= 0.07 / q90
    assert np.mean(w * s <= 0.07) >= 0.9
    with pytest.raises(ConfigError):
        split_scale(np.array([]))
    with pytest.raises(ConfigError):
        split_scale(np.array([0.1, -0.1]))


def test_unknown_split_names_it_and_the_valid_ones() -> None:
    with pytest.raises(ConfigError) as info:
        list_assets("validation")
    msg = str(info.value)
    assert "validation" in msg and "train" in msg and "test" in msg and "primitives" in msg
    assert isinstance(info.value, RtgError)


def _copy_folders(dst: Path, names: list[str]) -> Path:
    src = random_urdfs_dir()
    for n in names:
        shutil.copytree(src / n, dst / n)
    return dst


def test_custom_root_and_missing_asset(tmp_path: Path) -> None:
    root = _copy_folders(tmp_path / "ok", ["000", "001", "002", "010"])
    assert [a.name for a in list_assets("test", root=root)] == ["random_urdfs/000", "random_urdfs/010"]
    assert [a.name for a in list_assets("train", root=root)] == ["random_urdfs/001", "random_urdfs/002"]
    broken = _copy_folders(tmp_path / "broken", ["000", "020"])
    (broken / "020" / "020.obj").unlink()
    with pytest.raises(AssetError, match="020.obj"):
        list_assets("test", root=broken)
    no_urdf = _copy_folders(tmp_path / "no_urdf", ["030"])
    (no_urdf / "030" / "030.urdf").unlink()
    with pytest.raises(AssetError, match="030.urdf"):
        list_assets("test", root=no_urdf)
    with pytest.raises(AssetError):
        list_assets("test", root=tmp_path / "does_not_exist")


def test_size_report_is_consistent() -> None:
    r = size_report("test", percentiles=(50, 90))
    assets = list_assets("test")
    w = np.array([a.graspable_width for a in assets])
    assert r["n"] == 100 and r["scale"] == assets[0].scale
    assert r["scaled"]["graspable_width"][1] == pytest.approx(np.percentile(w, 90), abs=1e-5)
    assert r["native"]["graspable_width"][0] == pytest.approx(np.median(w) / r["scale"], abs=1e-5)
    assert r["scaled"]["fraction_graspable"] == pytest.approx(np.mean(w < GRASPABLE_WIDTH), abs=1e-4)
    for stage in ("native", "scaled"):
        s = r[stage]
        assert all(a <= b <= c for a, b, c in zip(s["smallest"], s["median"], s["largest"]))
    with pytest.raises(ConfigError):
        size_report("test", percentiles=(120,))


def test_world_aabb_is_tight_where_pybullet_is_loose(client: BulletClient) -> None:
    rng = np.random.default_rng(3)
    assets = [a for a in list_assets("test") if a.name in ("random_urdfs/690", "random_urdfs/120", "random_urdfs/000")]
    assets += [a for a in list_assets("primitives") if a.name in ("primitives/mug", "primitives/star_prism")]
    loose_gap = 0.0
    for a in assets:
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        centre = np.array([0.1, -0.2, 1.0])
        body = client.loadURDF(str(a.urdf), centre.tolist(), q.tolist(), globalScaling=a.scale)
        lo, hi = world_aabb(client, body, a)
        rays = ray_extent(client, body, centre, half=0.07, n=106)
        # rays see the surface plus PyBullet's ~1 mm margin; the grid may miss a sharp corner by ~1 mm
        np.testing.assert_array_less(rays[0], lo + 0.0015)
        np.testing.assert_array_less(lo - 0.0025, rays[0])
        np.testing.assert_array_less(hi - 0.0015, rays[1])
        np.testing.assert_array_less(rays[1], hi + 0.0025)
        plo, phi = map(np.array, client.getAABB(body))
        loose_gap = max(loose_gap, float(np.max(lo - plo)), float(np.max(phi - hi)))
        client.removeBody(body)
    assert loose_gap > 0.01  # PyBullet's own box of a rotated compound is centimetres too large
