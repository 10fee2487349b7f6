"""The grasp-search benchmark's quality against the physics: which contact-normal model does the hand agree with?

The benchmark (:mod:`rtg.bench.bo`) scores a top-down grasp on a primitive by the wrench-space
quality of its two jaw contacts, and the contacts' normals depend on a model (``normal_model``:
``"patch"``, ``"pad"``, ``"crease"``, :mod:`rtg.grasp.contacts`). The independent reference is the
simulator: the free-floating Panda hand of the dataset's physics label (:class:`rtg.sim.hand.FloatingHand`,
approach, close, lift, hold) tries every grasp of a grid over the 2-D benchmark box on the primitive standing
on a plane, dynamic and under gravity.

Per object and model the report gives how often "force closure" (signed quality > 0) agrees with "the hand
lifts it", how many lifted grasps the model calls not force closure, and how many of the grasps the model
puts within 20 % and 10 % of its optimum lift. A binary lift test cannot rank good grasps against better
ones, so these figures check a model's force-closure boundary and its top set, not its whole landscape.

The plane is at the bottom of the primitive's bounding box, and the primitive settles on it before the
grasps (3 mm for the compound meshes, whose pieces' collision margins pad the box); every grasp is moved by the
settled displacement (``settled_shift_m``; the settled rotation is ``settled_rotation_deg``), so that each tries
the place on the object the benchmark scores.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from rtg.errors import ConfigError

__all__ = ["physics_check"]

_SETTLE_STEPS = 100


def _lift_grid(name: str, R: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
    """Close-and-lift success (n,) of the grasps (R (n, 3, 3), P (n, 3), object frame) on the standing primitive."""
    import pybullet
    from pybullet_utils import bullet_client
    from scipy.spatial.transform import Rotation

    from rtg.sim.hand import FloatingHand
    from rtg.sim.primitives import primitive_urdf

    c = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
    try:
        c.setGravity(0.0, 0.0, -9.81)
        body = c.loadURDF(str(primitive_urdf(name)), basePosition=[0.0, 0.0, 0.0])
        lo, _ = c.getAABB(body)
        c.createMultiBody(0.0, c.createCollisionShape(pybullet.GEOM_PLANE), basePosition=[0.0, 0.0, float(lo[2])])
        # PyBullet reports the base's centre of mass, not the URDF frame: the settling is its displacement
        pos0, quat0 = c.getBasePositionAndOrientation(body)
        for _ in range(_SETTLE_STEPS):
            c.stepSimulation()
        pos, quat = c.getBasePositionAndOrientation(body)
        shift = np.asarray(pos, dtype=np.float64) - np.asarray(pos0, dtype=np.float64)
        turn = Rotation.from_quat(quat) * Rotation.from_quat(quat0).inv()
        rot_deg = float(np.degrees(turn.magnitude()))
        hand = FloatingHand(c)
        state = c.saveState()
        lift = np.zeros(len(P), dtype=bool)
        for i in range(len(P)):
            c.restoreState(state)
            lift[i] = hand.try_grasp(R[i], P[i] + shift, body)
    finally:
        c.disconnect()
    return lift, {"settled_shift_m": shift.tolist(), "settled_rotation_deg": rot_deg}


def _top_set(q: np.ndarray, level: str) -> np.ndarray:
    """(n,) bool: the grasps within ``level`` % of the best (none when no grasp is in force closure)."""
    best = float(q.max())
    return q >= (1.0 - int(level) / 100.0) * best if best > 0 else np.zeros(q.shape, dtype=bool)


def _model_stats(q: np.ndarray, lift: np.ndarray) -> dict[str, Any]:
    closure = q > 0
    out: dict[str, Any] = {
        "force_closure": int(closure.sum()),
        "agreement": float(np.mean(closure == lift)),
        "lifted_not_force_closure": int(np.sum(lift & ~closure)),
        "force_closure_not_lifted": int(np.sum(closure & ~lift)),
        "optimum": float(q.max()),
    }
    for lev in ("20", "10"):
        top = _top_set(q, lev)
        out[f"top{lev}"] = {"grasps": int(top.sum()), "lifted": int(np.sum(top & lift))}
    return out


def physics_check(objects: Sequence[str], *, grid: int = 41, normal_models: Sequence[str] | None = None,
                  mu: float = 0.5) -> dict[str, Any]:
    """Every grasp of a ``grid`` × ``grid`` grid over each primitive's 2-D benchmark box: quality per model, lift.

    Args:
        objects: primitive names (:data:`rtg.bench.bo.PRIMITIVES`).
        grid: grid points per axis (end points included).
        normal_models: models compared (default all of :data:`rtg.grasp.types.NORMAL_MODELS`).
        mu: friction coefficient of the quality (the hand's contacts use μ = 0.5 too).

    Returns:
        JSON-ready dict: ``objects[name]`` = ``{"grasps", "lifted", "settled_shift_m", "settled_rotation_deg",
        "seconds", "models": {model: {"force_closure", "agreement", "lifted_not_force_closure",
        "force_closure_not_lifted", "optimum", "top20": {"grasps", "lifted"}, "top10": {...}}},
        "top20_overlap": {"a|b": grasps in both top-20 % sets}}``, plus ``config``.
    """
    from rtg.bench.bo import PRIMITIVES, PrimitiveGraspProblem
    from rtg.grasp.types import NORMAL_MODELS
    from rtg.grasp.wrench import WrenchModel

    models = tuple(NORMAL_MODELS if normal_models is None else normal_models)
    for m in models:
        if m not in NORMAL_MODELS:
            raise ConfigError(f"normal_models: expected names from {NORMAL_MODELS}, found {m!r}")
    for o in objects:
        if o not in PRIMITIVES:
            raise ConfigError(f"objects: expected names from {PRIMITIVES}, found {o!r}")
    if not isinstance(grid, int) or grid < 2:
        raise ConfigError(f"grid: expected an integer >= 2, found {grid!r}")
    report: dict[str, Any] = {"config": {"objects": list(objects), "grid": grid, "normal_models": list(models),
                                         "mu": mu}, "objects": {}}
    for name in objects:
        t0 = time.perf_counter()
        wrenches = {m: WrenchModel.preset("benchmark", mu_mean=mu, normal_model=m) for m in models}
        problems = {m: PrimitiveGraspProblem(name, 2, wrench=w) for m, w in wrenches.items()}
        try:
            first = problems[models[0]]
            b = np.asarray(first.bounds)
            axes = [np.linspace(b[i, 0], b[i, 1], grid) for i in range(2)]
            G = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
            q = {m: p(G) for m, p in problems.items()}
            R, P = first.poses(G)
        finally:
            for p in problems.values():
                p.close()
        lift, settled = _lift_grid(name, R, P)
        entry: dict[str, Any] = {"grasps": int(len(G)), "lifted": int(lift.sum()), **settled,
                                 "models": {m: _model_stats(q[m], lift) for m in models}}
        tops = {m: _top_set(q[m], "20") for m in models}
        entry["top20_overlap"] = {f"{a}|{c}": int(np.sum(tops[a] & tops[c]))
                                  for i, a in enumerate(models) for c in models[i + 1:]}
        entry["seconds"] = time.perf_counter() - t0
        report["objects"][name] = entry
    return report
