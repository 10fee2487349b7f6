"""Demonstration files: the generator's properties and the CSV / NPZ loader's errors."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import AssetError, TrajectoryError
from rtg.trajectory import load_demos, minimum_jerk, synthesize_demos
from rtg.trajectory.demos import write_demo_csv


def test_synthetic_demos_are_human_like():
    demos = synthesize_demos(6, 11)
    assert synthesize_demos(6, 11)[2][1].tobytes() == demos[2][1].tobytes()  # seeded
    for t, x in demos:
        v = np.linalg.norm(np.gradient(x, t, axis=0), axis=1)
        assert v[0] < 1e-2 and v[-1] < 1e-2  # at rest at both ends
        peak = np.argmax(v) / (len(v) - 1)
        assert 0.3 < peak < 0.7  # bell-shaped speed, peak mid-movement
        lift = x[:, 2] - minimum_jerk(x[0], x[-1], t, t[-1])[0][:, 2]
        assert 0.039 < lift.max() < 0.081  # the documented lift h ~ U(4, 8) cm
        assert 0.9 - 1e-9 <= t[-1] <= 1.5 + 1e-9


def test_minimum_jerk_closed_form():
    t = np.linspace(0, 2, 201)
    x, v, a, j = minimum_jerk(np.zeros(3), np.array([1.0, 2.0, 0.0]), t, 2.0)
    np.testing.assert_allclose(x[-1], [1, 2, 0])
    np.testing.assert_allclose(v[100], [15 / 8 / 2, 15 / 8, 0])  # peak speed 1.875 D / T at mid-time
    np.testing.assert_allclose(np.gradient(x, t, axis=0)[5:-5], v[5:-5], atol=1e-3)
    np.testing.assert_allclose(np.gradient(a, t, axis=0)[5:-5], j[5:-5], atol=1e-2)


def test_csv_and_npz_roundtrip(tmp_path):
    t, x = synthesize_demos(1, 4)[0]
    write_demo_csv(tmp_path / "a.csv", t, x)
    np.savez(tmp_path / "b.npz", t=t, x=x)
    np.savez(tmp_path / "c.npz", t=t, x=x[:, 0], y=x[:, 1], z=x[:, 2])
    out = load_demos(tmp_path)
    assert len(out) == 3
    for tt, xx in out:
        np.testing.assert_allclose(tt, t, atol=1e-6)
        np.testing.assert_allclose(xx, x, atol=1e-6)


def test_loader_errors(tmp_path):
    with pytest.raises(AssetError, match="does not exist"):
        load_demos(tmp_path / "missing.csv")
    with pytest.raises(AssetError, match="holds no"):
        load_demos(tmp_path)
    (tmp_path / "cols.csv").write_text("t,x,y\n0,1,2\n1,2,3\n2,3,4\n")
    with pytest.raises(TrajectoryError, match="cols.csv.*missing"):
        load_demos(tmp_path / "cols.csv")
    (tmp_path / "nan.csv").write_text("t,x,y,z\n0,1,2,3\n1,nan,2,3\n2,3,4,5\n")
    with pytest.raises(TrajectoryError, match="nan.csv.*NaN"):
        load_demos(tmp_path / "nan.csv")
    (tmp_path / "short.csv").write_text("t,x,y,z\n0,1,2,3\n")
    with pytest.raises(TrajectoryError, match="short.csv.*at least 3"):
        load_demos(tmp_path / "short.csv")
    np.savez(tmp_path / "bad.npz", q=np.zeros(3))
    with pytest.raises(TrajectoryError, match="bad.npz"):
        load_demos(tmp_path / "bad.npz")
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(TrajectoryError, match="suffix"):
        load_demos(tmp_path / "x.txt")
