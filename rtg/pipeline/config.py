"""Configuration and results of one reach-to-grasp episode."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from rtg.errors import ConfigError
from rtg.planning.planner import PlannerConfig
from rtg.sim.config import SimConfig

__all__ = ["EpisodeConfig", "ExecutionConfig", "EpisodeResult", "STAGES", "RANDOM_COLOR_QUERY"]

#: The components an episode reports (the seed slides' table); ``failed_stage`` is always one of them.
STAGES = ("discovered", "reached", "grasped")
#: ``EpisodeConfig.query`` value that asks for the colour of one visible object drawn by the episode's seed.
RANDOM_COLOR_QUERY = "color"


@dataclass(frozen=True)
class ExecutionConfig:
    """How the planned grasp is executed on the Panda.

    Attributes:
        pregrasp_offset: metres the pre-grasp pose stands back from the grasp along the approach axis.
        lift_height: metres the object is lifted after closing.
        approach_speed: m/s of the straight-line approach and of the lift.
        grip_force: N per finger.
    """

    pregrasp_offset: float = 0.10
    lift_height: float = 0.20
    approach_speed: float = 0.10
    grip_force: float = 60.0

    def __post_init__(self) -> None:
        for name in ("pregrasp_offset", "lift_height", "approach_speed", "grip_force"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0):
                raise ConfigError(f"ExecutionConfig.{name}: expected a number > 0, found {v!r}")


@dataclass(frozen=True)
class EpisodeConfig:
    """One episode: the scene, what is asked for, how the grasp is planned and how it is executed.

    Attributes:
        seed: scene, query and search seed; the same seed gives the same episode.
        query: ``"color"`` (the colour of a visible object drawn by the seed), or any
            :meth:`rtg.detect.Query.parse` text: ``"largest"``, ``"smallest"``, ``"nearest"`` (to the camera),
            ``"color=<name>"``, ``"color=<name>,smallest"``.
        use_mask: search inside the target's mask (True) or over the whole table (False, ``--no-mask``).
        video_dir: write an MP4/GIF of the episode into this folder (None: no video).
        sim: the scene (:class:`rtg.sim.SimConfig`: object split, number of objects, camera).
        planner: discovery, network and grasp search (:class:`rtg.planning.PlannerConfig`).
        execution: reach and grasp execution (:class:`ExecutionConfig`).
    """

    seed: int = 0
    query: str = RANDOM_COLOR_QUERY
    use_mask: bool = True
    video_dir: str | None = None
    sim: SimConfig = SimConfig()
    planner: PlannerConfig = PlannerConfig()
    execution: ExecutionConfig = ExecutionConfig()

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError(f"EpisodeConfig.seed: expected an int >= 0, found {self.seed!r}")
        if not isinstance(self.query, str):
            raise ConfigError(f"EpisodeConfig.query: expected a string, found {type(self.query).__name__}")
        if self.query != RANDOM_COLOR_QUERY:
            from rtg.detect.query import Query

            try:
                Query.parse(self.query)
            except ConfigError as exc:
                raise ConfigError(f"EpisodeConfig.query: expected {RANDOM_COLOR_QUERY!r} or a query; {exc}") from None
        for name, cls in (("sim", SimConfig), ("planner", PlannerConfig), ("execution", ExecutionConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"EpisodeConfig.{name}: expected a {cls.__name__}, found "
                                  f"{type(getattr(self, name)).__name__}")


@dataclass
class EpisodeResult:
    """What happened in one episode.

    Attributes:
        seed: the episode's seed.
        discovered: the selected detection has IoU >= 0.5 with the target's ground-truth mask.
        reached: the TCP ended within 1 cm / 5° of the pre-grasp pose without touching table or objects.
        grasped: the target is >= 10 cm above the table and held after 2 s.
        attempted: per stage, whether it ran (a failed stage ends the episode).
        failed_stage: the first stage that failed, one of :data:`STAGES` (None on success): a scene that could
            not be built counts as ``discovered``, a grasp that could not be planned as ``grasped``.
        reason: why it failed, in words.
        target: ground-truth target (name, colour, id) or None.
        query: the query asked.
        iou: IoU of the selected detection with the target's ground truth (0 when none).
        grasp: planned image grasp [u, v, z, θ] or None; quality: its predicted success probability.
        quality_evaluations: grasps the search evaluated.
        pose: planned world TCP pose {"position", "quaternion"} or None.
        reach_error: {"position_m", "rotation_rad"} at the end of the reach, or None.
        timings: wall seconds per stage (``capture``, ``discover``, ``plan``, ``reach``, ``grasp``, ``total``).
        num_objects: objects in the scene.
        video: path of the episode's video, if written.
    """

    seed: int
    discovered: bool = False
    reached: bool = False
    grasped: bool = False
    attempted: dict[str, bool] = field(default_factory=lambda: {s: False for s in STAGES})
    failed_stage: str | None = None
    reason: str | None = None
    target: dict[str, Any] | None = None
    query: str = ""
    iou: float = 0.0
    grasp: list[float] | None = None
    quality: float | None = None
    quality_evaluations: int = 0
    pose: dict[str, list[float]] | None = None
    reach_error: dict[str, float] | None = None
    timings: dict[str, float] = field(default_factory=dict)
    num_objects: int = 0
    video: str | None = None

    @property
    def success(self) -> bool:
        """All three stages succeeded."""
        return self.discovered and self.reached and self.grasped

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        from dataclasses import asdict

        d = asdict(self)
        d["success"] = self.success
        return d
