"""Reaching demonstrations: the synthetic generator behind ``data/demos/`` and a loader for recorded ones.

The shipped demonstrations are **synthetic** (no human was recorded). :func:`synthesize_demos` draws each
one from a documented generative model of human point-to-point reaching:

* a minimum-jerk profile x0 + (g − x0)(10σ³ − 15σ⁴ + 6σ⁵), σ = t/T (Flash & Hogan 1985: straight path,
  bell-shaped speed, at rest at both ends);
* plus a lift-and-descend arc along world z, h·b(σ), and a small sideways bow, l·b(σ), with
  b(σ) = σ³(1 − σ)⁴ / max b (peak at σ = 3/7: the hand rises early and comes down onto the object from above;
  zero velocity and acceleration at both ends);
* seeded variability: start near the Panda's home TCP, goal a pre-grasp point over the object workspace,
  duration T ~ U(0.9, 1.5) s (so the demonstrations have different lengths at 100 Hz), h ~ U(0.04, 0.08) m,
  l ~ N(0, 0.01) m. No measurement noise is added.

Files: CSV with a header ``t,x,y,z`` (seconds, metres, world frame) or NPZ with arrays ``t`` (T,) and
``x`` (T, 3) (or ``t``, ``x``, ``y``, ``z`` columns).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rtg.errors import AssetError, TrajectoryError
from rtg.jsonio import atomic_path
from rtg.trajectory.dmp import validate_demo

__all__ = ["synthesize_demos", "write_demo_csv", "load_demos", "load_demo", "shipped_demos", "minimum_jerk"]

Demo = tuple[np.ndarray, np.ndarray]


def minimum_jerk(x0: np.ndarray, goal: np.ndarray, t: np.ndarray, duration: float) -> tuple[np.ndarray, ...]:
    """Straight-line minimum-jerk motion: positions, velocities, accelerations, jerks, each (N, 3).

    Args:
        x0, goal: (3,) m. t: (N,) s. duration: s (> 0); after it the motion rests at goal.
    """
    s = np.clip(np.asarray(t, float) / duration, 0.0, 1.0)[:, None]
    d = np.asarray(goal, float) - np.asarray(x0, float)
    inside = ((np.asarray(t) >= 0) & (np.asarray(t) <= duration))[:, None]
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    v = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration * inside
    a = (60 * s - 180 * s**2 + 120 * s**3) / duration**2 * inside
    j = (60 - 360 * s + 360 * s**2) / duration**3 * inside
    return x0 + p * d, v * d, a * d, j * d


def _bump(s: np.ndarray) -> np.ndarray:
    peak = (3 / 7) ** 3 * (4 / 7) ** 4
    return s**3 * (1 - s) ** 4 / peak


def synthesize_demos(
    n: int = 10,
    rng: np.random.Generator | int = 0,
    *,
    rate_hz: float = 100.0,
    table_height: float = 0.40,
) -> list[Demo]:
    """Draw n synthetic human-like reaches (see the module docstring).

    Args:
        n: number of demonstrations (≥ 1).
        rng: generator or seed.
        rate_hz: sampling rate, Hz.
        table_height: world z of the table top, m (goals are 10–15 cm above it).

    Returns:
        list of (t (T_i,), x (T_i, 3)).
    """
    if n < 1:
        raise TrajectoryError(f"synthesize_demos n: expected ≥ 1, found {n}")
    rng = np.random.default_rng(rng)
    demos: list[Demo] = []
    for _ in range(n):
        x0 = np.array([0.30, 0.0, 0.70]) + rng.uniform(-0.03, 0.03, 3)
        goal = np.array([rng.uniform(0.40, 0.70), rng.uniform(-0.20, 0.20), table_height + rng.uniform(0.10, 0.15)])
        T = rng.uniform(0.9, 1.5)
        t = np.arange(int(round(T * rate_hz)) + 1) / rate_hz
        T = float(t[-1])
        x, *_ = minimum_jerk(x0, goal, t, T)
        b = _bump(t / T)[:, None]
        d = goal - x0
        side = np.cross([0.0, 0.0, 1.0], d)
        side /= np.linalg.norm(side)
        x = x + rng.uniform(0.04, 0.08) * b * np.array([0.0, 0.0, 1.0]) + rng.normal(0.0, 0.01) * b * side
        demos.append((t, x))
    return demos


def write_demo_csv(path: str | Path, t: np.ndarray, x: np.ndarray) -> None:
    """Write one demonstration as CSV ``t,x,y,z`` atomically (temp file + rename)."""
    data = np.column_stack([t, x])
    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        np.savetxt(fh, data, delimiter=",", header="t,x,y,z", comments="", fmt="%.6f")


def load_demo(path: str | Path) -> Demo:
    """Load one demonstration from CSV (header with columns t, x, y, z) or NPZ (t and x, or t, x, y, z).

    Raises:
        AssetError: the file is missing or unreadable.
        TrajectoryError: missing columns, wrong shapes, NaN, < 3 samples, non-increasing times (names the file).
    """
    path = Path(path)
    if not path.is_file():
        raise AssetError(f"demonstration file {path} does not exist")
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            arr = np.genfromtxt(path, delimiter=",", names=True, dtype=np.float64)
            names = [n.strip().lower() for n in (arr.dtype.names or ())]
            missing = [c for c in ("t", "x", "y", "z") if c not in names]
            if missing:
                raise TrajectoryError(f"{path}: expected CSV columns t,x,y,z; missing {missing}, found {names}")
            arr = np.atleast_1d(arr)
            cols = {n.strip().lower(): arr[n] for n in arr.dtype.names}
            t, x = cols["t"], np.column_stack([cols["x"], cols["y"], cols["z"]])
        elif suffix == ".npz":
            with np.load(path) as z:
                keys = set(z.files)
                if {"t", "x"} <= keys and z["x"].ndim == 2:
                    t, x = z["t"], z["x"]
                elif {"t", "x", "y", "z"} <= keys:
                    t, x = z["t"], np.column_stack([z["x"], z["y"], z["z"]])
                else:
                    raise TrajectoryError(f"{path}: expected NPZ arrays t (T,) and x (T, 3), found {sorted(keys)}")
        else:
            raise TrajectoryError(f"{path}: expected a .csv or .npz demonstration, found suffix {suffix!r}")
    except (OSError, ValueError) as exc:
        if isinstance(exc, TrajectoryError):
            raise
        raise AssetError(f"cannot read demonstration {path}: {exc}") from exc
    try:
        return validate_demo(0, (t, x))
    except TrajectoryError as exc:
        raise TrajectoryError(f"{path}: {str(exc).replace('demos[0]: ', '')}") from exc


def load_demos(path_or_dir: str | Path) -> list[Demo]:
    """Load a demonstration file, or every ``*.csv`` / ``*.npz`` in a folder (sorted by name).

    Raises:
        AssetError: the path is missing or the folder holds no demonstration.
        TrajectoryError: a file's content is bad (see :func:`load_demo`).
    """
    p = Path(path_or_dir)
    if p.is_dir():
        files = sorted([f for f in p.iterdir() if f.suffix.lower() in (".csv", ".npz")])
        if not files:
            raise AssetError(f"demonstration folder {p} holds no .csv or .npz file")
        return [load_demo(f) for f in files]
    return [load_demo(p)]


def shipped_demos() -> list[Demo]:
    """The synthetic demonstrations shipped in ``data/demos/`` (see its README)."""
    from rtg.paths import data_path

    return load_demos(data_path("demos"))
