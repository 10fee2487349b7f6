"""``rtg/ReachToGrasp-v0``: one reach-to-grasp attempt per episode, as a gymnasium environment.

Observation (a ``Dict``):

* ``rgb`` — (H, W, 3) uint8 camera image;
* ``depth`` — (H, W, 1) float32, metres along the optical axis;
* ``K`` — (3, 3) float32 intrinsics, pixels;
* ``mask`` — (H, W) uint8, 1 on the target object (from depth-seeded GrabCut and the query, or from
  ground truth with ``mask_source="ground_truth"``; all 0 when the target was not found).

Action: an image grasp ``[u px, v px, z m, θ rad]`` (``Box``; θ in [−π/2, π/2]). One ``step`` runs the whole
reach (iLQR-optimised impedance DMP to the pre-grasp pose) and the grasp (approach, close, lift, hold) and
ends the episode: reward 1.0 when the target is lifted and held, else 0.0; ``info`` carries the stage results
(``discovered``, ``reached``, ``grasped``, ``failed_stage``, ``reason``, ``pose``, ``reach_error``, ``iou``);
wall-clock stage timings are in ``env.unwrapped.last_timings`` (not in ``info``, which must be deterministic).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rtg.errors import ConfigError

if TYPE_CHECKING:
    from rtg.planning import PlannerConfig

__all__ = ["ReachToGraspEnv"]


class ReachToGraspEnv(gym.Env):
    """One reach-to-grasp attempt per episode (see the module docstring for the spaces).

    Args:
        object_split: ``"train"`` / ``"test"`` / ``"primitives"``.
        num_objects: objects on the table (>= 1).
        query: as :class:`rtg.pipeline.EpisodeConfig.query` (default: a random object's colour).
        scene: the simulator's scene kind (:data:`rtg.sim.config.SCENES`: ``"tabletop"`` or ``"realistic"``).
        planner: the planner's settings (:class:`rtg.planning.PlannerConfig`); only its discovery runs here,
            since the agent chooses the grasp.
        mask_source: ``"detection"`` (GrabCut + query, as the pipeline) or ``"ground_truth"``.
        render_mode: ``None`` or ``"rgb_array"`` (the camera image).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        object_split: str = "test",
        num_objects: int = 2,
        query: str = "color",
        mask_source: str = "detection",
        render_mode: str | None = None,
        planner: PlannerConfig | None = None,
        scene: str = "tabletop",
    ) -> None:
        from rtg.pipeline import EpisodeConfig
        from rtg.planning import Planner, PlannerConfig
        from rtg.sim import SimConfig, World

        if mask_source not in ("detection", "ground_truth"):
            raise ConfigError(f"mask_source: expected 'detection' or 'ground_truth', found {mask_source!r}")
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode: expected None or 'rgb_array', found {render_mode!r}")
        if num_objects < 1:
            raise ConfigError(f"num_objects: expected >= 1, found {num_objects}")
        sim = SimConfig(num_objects=num_objects, object_split=object_split, scene=scene)
        self.episode_config = EpisodeConfig(query=query, sim=sim,
                                            planner=planner if planner is not None else PlannerConfig())
        self.mask_source = mask_source
        self.render_mode = render_mode
        self._planner = Planner(self.episode_config.planner)
        self._world = World(self.episode_config.sim)
        cam = self._world.config.camera
        H, W = cam.height, cam.width
        self.observation_space = spaces.Dict(
            {
                "rgb": spaces.Box(0, 255, (H, W, 3), np.uint8),
                "depth": spaces.Box(0.0, cam.far, (H, W, 1), np.float32),
                "K": spaces.Box(0.0, 1e5, (3, 3), np.float32),
                "mask": spaces.Box(0, 1, (H, W), np.uint8),
            }
        )
        self.action_space = spaces.Box(
            low=np.array([0.0, 0.0, cam.near, -np.pi / 2], np.float32),
            high=np.array([W - 1.0, H - 1.0, cam.far, np.pi / 2], np.float32),
            dtype=np.float32,
        )
        self._obs = None
        self._state: dict[str, Any] = {}
        self.last_timings: dict[str, float] = {}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        from rtg.pipeline.episode import ground_truth_target, obstacles_from_detections  # the pipeline's rules

        scene_seed = int(self.np_random.integers(0, 2**31 - 1))
        obs = self._world.reset(seed=scene_seed)
        rng = np.random.default_rng([scene_seed, 7])
        target, query = ground_truth_target(obs, self.episode_config.query, rng)
        mask = np.zeros(obs.depth.shape, bool)
        detections, det, discovered, iou = [], None, False, 0.0
        if target is not None:
            if self.mask_source == "ground_truth":
                mask = obs.seg == target.id
                discovered, iou = True, 1.0
            else:
                from rtg.detect import Query, mask_iou

                located = self._planner.locate(obs.depth, obs.K, obs.rgb, query=Query.parse(query), rng=rng)
                detections, det = located.detections, located.target
                if det is not None:
                    mask = det.mask
                    iou = float(mask_iou(det.mask, obs.seg == target.id))
                    discovered = iou >= 0.5
        self._obs = obs
        self._state = {
            "target": target, "query": query, "discovered": discovered, "iou": iou, "scene_seed": scene_seed,
            "obstacles": obstacles_from_detections(detections, det, obs),
        }
        info = {"query": query, "discovered": discovered, "iou": iou, "scene_seed": scene_seed,
                "target": None if target is None else {"name": target.name, "color": target.color}}
        return self._observation(mask), info

    def _observation(self, mask: np.ndarray) -> dict[str, np.ndarray]:
        o = self._obs
        return {
            "rgb": o.rgb.copy(),
            "depth": np.clip(o.depth, 0.0, self._world.config.camera.far)[..., None].astype(np.float32),
            "K": o.K.astype(np.float32),
            "mask": mask.astype(np.uint8),
        }

    def step(self, action):
        from rtg.grasp import image_grasp_to_pose
        from rtg.pipeline.config import EpisodeResult
        from rtg.pipeline.episode import StageFailed, reach_and_grasp

        if self._obs is None:
            raise ConfigError("ReachToGraspEnv.step: call reset() first")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (4,) or not np.all(np.isfinite(a)):
            raise ConfigError(f"ReachToGraspEnv.step: expected a finite action [u, v, z, theta], found {action!r}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        st = self._state
        res = EpisodeResult(seed=st["scene_seed"], num_objects=len(self._obs.objects))
        res.attempted["discovered"], res.discovered, res.iou = True, st["discovered"], st["iou"]
        if st["target"] is None:
            res.failed_stage, res.reason = "discovered", "no object in the scene matches the query"
        else:
            try:
                pose = image_grasp_to_pose(a, self._obs.K)
                reach_and_grasp(self.episode_config, self._world, self._obs, pose, st["obstacles"],
                                self._world.object_ids[st["target"].id], res)
            except StageFailed as f:
                res.failed_stage, res.reason = f.stage, f.reason
        reward = 1.0 if res.grasped else 0.0
        info = {k: v for k, v in res.to_dict().items() if k in (
            "discovered", "reached", "grasped", "attempted", "failed_stage", "reason", "pose", "reach_error",
            "iou")}
        self.last_timings = dict(res.timings)  # wall-clock seconds per stage (kept out of info: not deterministic)
        mask = np.zeros(self._obs.depth.shape, bool)
        return self._observation(mask), reward, True, False, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._world.capture().rgb
        return None

    def close(self) -> None:
        self._world.close()
