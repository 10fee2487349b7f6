"""One reach-to-grasp episode, stage by stage.

scene (seeded) → capture → :class:`rtg.planning.Planner` (discover + select the queried object → GQ-CNN +
search inside its mask → grasp) → IoU of the selected object against ground truth → 6-D grasp pose and
pre-grasp pose → iLQR-optimised impedance-DMP reach avoiding the other objects → approach, close, lift, hold →
:class:`EpisodeResult`. A failed stage ends the episode with its reason; an exception inside a stage is reported
as that stage's failure, never raised out of the run.
"""

from __future__ import annotations

import logging
import time
import traceback
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from rtg.errors import RtgError
from rtg.pipeline.config import RANDOM_COLOR_QUERY, EpisodeConfig, EpisodeResult

__all__ = ["run_episode", "ground_truth_target", "reach_and_grasp", "StageFailed", "obstacles_from_detections"]

_log = logging.getLogger(__name__)

#: Success tolerances of the reaching stage (the pre-grasp pose).
REACH_TOL_POS = 0.01
REACH_TOL_ROT = float(np.deg2rad(5.0))
#: An object displaced more than this during the reach counts as a collision, metres.
COLLISION_DISPLACEMENT = 0.005
#: A ground-truth object needs this many visible pixels to be asked for.
MIN_VISIBLE_PX = 40


class StageFailed(Exception):
    """A stage failed; ``stage`` names it and ``reason`` says why (ends the episode cleanly)."""

    def __init__(self, stage: str, reason: str) -> None:
        super().__init__(reason)
        self.stage, self.reason = stage, reason


@contextmanager
def _timed(timings: dict[str, float], name: str):
    t0 = time.perf_counter()
    try:
        yield
    finally:
        timings[name] = timings.get(name, 0.0) + time.perf_counter() - t0


def _metric_area(mask: np.ndarray, depth: np.ndarray, fx: float) -> float:
    """Visible surface area of a mask, m² (each pixel covers (z / fx)² at depth z)."""
    z = depth[mask].astype(np.float64)
    z = z[np.isfinite(z) & (z > 0)]
    return float(np.sum((z / fx) ** 2))


def ground_truth_target(obs, query: str, rng: np.random.Generator) -> tuple[object | None, str]:
    """The object a query refers to, from ground truth, and the query string actually asked.

    ``"color"`` draws one visible object with ``rng`` and asks for its colour (``"color=<name>"``); any other
    query is read by :meth:`rtg.detect.Query.parse` and applied to the visible objects as
    :func:`rtg.detect.select` applies it to detections: the colour filters (None when no visible object has
    it), then ``largest`` / ``smallest`` compare visible metric area (the default: largest) and ``nearest`` the
    distance of the visible surface's median point to the camera.
    """
    from rtg.detect.query import Query

    visible = [o for o in obs.objects if int((obs.seg == o.id).sum()) >= MIN_VISIBLE_PX]
    if not visible:
        return None, query
    if query == RANDOM_COLOR_QUERY:
        o = visible[int(rng.integers(len(visible)))]
        return o, f"color={o.color}"
    q = Query.parse(query)
    if q.color is not None:
        visible = [o for o in visible if o.color == q.color]
        if not visible:
            return None, query
    if len(visible) == 1:
        return visible[0], query
    if q.nearest:
        dists = [float(np.linalg.norm(np.median(_camera_points(obs, obs.seg == o.id), axis=0))) for o in visible]
        return visible[int(np.argmin(dists))], query
    fx = float(obs.K[0, 0])
    areas = [_metric_area(obs.seg == o.id, obs.depth, fx) for o in visible]
    return visible[int(np.argmin(areas)) if q.smallest else int(np.argmax(areas))], query


def obstacles_from_detections(detections, target, obs):
    """Axis-aligned world boxes around every detection but the target (from their back-projected pixels)."""
    from rtg.trajectory.reaching import Obstacles

    lo, hi = [], []
    for d in detections:
        if d is target:
            continue
        pw = _world_points(obs, d.mask)
        if len(pw) < 5:
            continue
        a, b = pw.min(axis=0), pw.max(axis=0)
        a[2] = obs.table_height  # the object stands on the table: the box reaches down to it
        lo.append(a)
        hi.append(b)
    return Obstacles(box_lo=np.array(lo).reshape(-1, 3), box_hi=np.array(hi).reshape(-1, 3))


def run_episode(config: EpisodeConfig, *, model=None, discovery=None) -> EpisodeResult:
    """Run one episode; never raises for a failure inside a stage (it is reported in the result).

    Args:
        config: the episode.
        model: a loaded ``rtg.grasp_net.QualityModel`` (None: load ``config.planner.model`` or the shipped one).
        discovery: a ``rtg.detect.GrabCutDiscovery`` (None: one built from ``config.planner.discovery``).

    Returns:
        :class:`EpisodeResult`.
    """
    from rtg.sim import World

    res = EpisodeResult(seed=config.seed, num_objects=config.sim.num_objects)
    timings = res.timings
    t_start = time.perf_counter()
    world = None
    recorder = None
    try:
        res.attempted["discovered"] = True  # a scene that cannot be built fails discovery
        with _timed(timings, "setup"):
            world = World(config.sim)
            obs = world.reset(seed=config.seed)
        if config.video_dir is not None:
            from rtg.eval.video import VideoRecorder, draw_detection_and_grasp

            recorder = VideoRecorder()
            recorder.add_title(draw_detection_and_grasp(obs.rgb, None, None, obs.K))
            world.add_step_hook(recorder)
        _run_stages(config, world, obs, res, model, discovery, recorder)
    except StageFailed as f:
        res.failed_stage, res.reason = f.stage, f.reason
    except Exception as exc:  # noqa: BLE001 - the run must go on; the reason is recorded
        res.failed_stage = _current_stage(res)
        res.reason = f"{type(exc).__name__}: {exc}"
        _log.debug("episode %d failed in %s:\n%s", config.seed, res.failed_stage, traceback.format_exc())
    finally:
        timings["total"] = time.perf_counter() - t_start
        if recorder is not None:
            try:
                path = recorder.save(Path(config.video_dir) / f"episode_{config.seed:05d}.mp4")
                res.video = str(path)
            except Exception as exc:  # noqa: BLE001 - a video problem must not lose the episode
                _log.warning("episode %d: could not write the video: %s", config.seed, exc)
        if world is not None:
            world.close()
    return res


def _current_stage(res: EpisodeResult) -> str:
    """The stage an unexpected exception interrupted: the last one attempted and not yet passed."""
    if res.attempted["grasped"]:
        return "grasped"
    if res.attempted["reached"]:
        return "reached"
    return "grasped" if res.discovered else "discovered"


def _run_stages(config: EpisodeConfig, world, obs, res: EpisodeResult, model, discovery, recorder=None) -> None:
    from rtg.detect import Query, mask_iou
    from rtg.planning import Planner

    rng = np.random.default_rng([config.seed, 7])
    timings = res.timings
    planner = Planner(config.planner, model=model, discovery=discovery)

    # ---- discovery and grasp planning: the planner, on the camera's images
    target, query = ground_truth_target(obs, config.query, rng)
    res.query = query
    if target is None:
        with _timed(timings, "discover"):
            located = planner.locate(obs.depth, obs.K, obs.rgb, rng=rng)
        what = "the table is empty" if not obs.objects else f"no object in the scene matches {query!r}"
        raise StageFailed("discovered", f"{what} ({len(located.detections)} detection(s))")
    res.target = {"id": target.id, "name": target.name, "color": target.color}
    region = None if config.use_mask else _table_region(obs)
    plan = planner.plan(obs.depth, obs.K, obs.rgb, query=Query.parse(query), rng=rng, region=region)
    for stage, keys in (("discover", ("validate", "discover", "select")), ("load_model", ("model",)),
                        ("plan", ("view", "search", "pose"))):
        timings[stage] = timings.get(stage, 0.0) + sum(plan.timings.get(k, 0.0) for k in keys)
    if plan.detection is None:
        raise StageFailed("discovered", f"no detection matches {query!r}: {plan.reason.removeprefix('no grasp: ')}")
    res.iou = float(mask_iou(plan.detection.mask, obs.seg == target.id))
    res.discovered = res.iou >= 0.5
    if not res.discovered:
        raise StageFailed("discovered", f"selected detection has IoU {res.iou:.2f} < 0.5 with the target")
    if plan.grasp is None:
        res.attempted["grasped"] = True
        raise StageFailed("grasped", f"grasp planning failed: {plan.reason.removeprefix('no grasp: ')}")
    grasp = np.array([plan.grasp.u, plan.grasp.v, plan.grasp.z, plan.grasp.theta])
    res.grasp = [float(x) for x in grasp]
    if recorder is not None:
        from rtg.eval.video import draw_detection_and_grasp

        recorder.add_title(draw_detection_and_grasp(obs.rgb, plan.detection.mask, grasp, obs.K))
    res.quality = float(plan.quality)
    res.quality_evaluations = plan.evaluations
    reach_and_grasp(config, world, obs, plan.pose_camera,
                    obstacles_from_detections(plan.detections, plan.detection, obs), world.object_ids[target.id], res)


def reach_and_grasp(config: EpisodeConfig, world, obs, pose_camera, obstacles, target_body: int,
                    res: EpisodeResult) -> None:
    """Stages 4–5 for a given image grasp: pre-grasp reach, then approach, close, lift, hold.

    Fills ``res`` (``pose``, ``reached``, ``reach_error``, ``grasped``, timings) and raises the internal
    stage failure on the first stage that fails. Used by :func:`run_episode` and the gymnasium env.

    Args:
        pose_camera: the planned TCP pose (:class:`rtg.grasp.GripperPose`) in ``obs``'s camera frame (an
            image grasp gives one through :func:`rtg.grasp.image_grasp_to_pose` with ``T_world_cam=None``).
        obstacles: ``rtg.trajectory.reaching.Obstacles`` to avoid on the way to the pre-grasp pose.
        target_body: PyBullet body id of the object to lift.
    """
    from rtg.pipeline.execute import choose_jaw_orientation, execute_grasp, reachable_approach
    from rtg.trajectory.execute import execute_reach

    timings = res.timings
    pose = pose_camera.transformed(obs.T_world_cam, frame="world")
    _, q_home = world.robot.tcp_pose()
    quat = choose_jaw_orientation(np.asarray(pose.quaternion), q_home)
    position = np.asarray(pose.position, float)
    ex_cfg = config.execution
    quat, pre, tilt = reachable_approach(world.robot, position, quat, ex_cfg.pregrasp_offset)
    res.pose = {"position": position.tolist(), "quaternion": quat.tolist(), "pregrasp": pre.tolist(),
                "approach_tilt": tilt}

    # ---- reaching
    res.attempted["reached"] = True
    before = {b: world.object_pose(b)[0] for b in world.object_ids}
    with _timed(timings, "reach"):
        try:
            ex = execute_reach(world, pre, quat, obstacles)
        except RtgError as exc:
            raise StageFailed("reached", f"no reach to the pre-grasp pose: {exc}") from exc
    moved = [
        b for b in world.object_ids if np.linalg.norm(world.object_pose(b)[0] - before[b]) > COLLISION_DISPLACEMENT
    ]
    res.reach_error = {"position_m": float(ex.position_error), "rotation_rad": float(ex.rotation_error)}
    res.reached = (
        ex.position_error <= REACH_TOL_POS and ex.rotation_error <= REACH_TOL_ROT and not ex.table_contact and not moved
    )
    if not res.reached:
        why = []
        if ex.position_error > REACH_TOL_POS or ex.rotation_error > REACH_TOL_ROT:
            err_mm, err_deg = 1000 * ex.position_error, np.degrees(ex.rotation_error)
            why.append(f"ended {err_mm:.1f} mm / {err_deg:.1f}° from the pre-grasp")
        if ex.table_contact:
            why.append("touched the table")
        if moved:
            why.append(f"pushed {len(moved)} object(s)")
        raise StageFailed("reached", "; ".join(why))

    # ---- grasping
    res.attempted["grasped"] = True
    with _timed(timings, "grasp"):
        g = execute_grasp(world, position, quat, target_body, lift_height=ex_cfg.lift_height,
                          speed=ex_cfg.approach_speed, force=ex_cfg.grip_force)
    res.grasped = g.grasped
    if not g.grasped:
        if g.closed_width < 0.002:
            raise StageFailed("grasped", "the gripper closed on nothing")
        raise StageFailed(
            "grasped", f"object not held: its bottom is {g.object_bottom - world.table_height:.3f} m above the table"
        )


def _camera_points(obs, mask: np.ndarray) -> np.ndarray:
    """(N, 3) camera-frame points of the mask's pixels with a valid depth, metres."""
    from rtg.camera import backproject_pixels

    v, u = np.nonzero(mask)
    z = obs.depth[v, u].astype(np.float64)
    ok = np.isfinite(z) & (z > 0)
    return backproject_pixels(np.c_[u[ok], v[ok]], z[ok], obs.K)


def _world_points(obs, mask: np.ndarray) -> np.ndarray:
    """(N, 3) world points of the mask's pixels with a valid depth, metres."""
    return _camera_points(obs, mask) @ obs.T_world_cam[:3, :3].T + obs.T_world_cam[:3, 3]


def _table_region(obs) -> np.ndarray:
    """Pixels whose back-projection lies over the table top (for ``use_mask=False``: the whole table)."""
    valid = np.isfinite(obs.depth) & (obs.depth > 0)
    pw = _world_points(obs, valid)
    (cx, cy), (ex, ey) = obs.table_center_xy, obs.table_extent
    inside = (np.abs(pw[:, 0] - cx) < ex) & (np.abs(pw[:, 1] - cy) < ey)
    out = np.zeros(obs.depth.shape, bool)
    out[np.nonzero(valid)] = inside
    return out
