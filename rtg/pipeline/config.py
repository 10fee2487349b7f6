"""Configuration and results of one reach-to-grasp episode."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from rtg.errors import ConfigError

__all__ = ["EpisodeConfig", "EpisodeResult", "STAGES", "SEARCHES", "QUERY_KINDS"]

STAGES = ("discovered", "reached", "grasped")
SEARCHES = ("ucb", "ei", "random", "cem")
#: How the episode picks what to ask for when ``query`` is None: the colour of one object chosen by the seed.
QUERY_KINDS = ("color", "largest", "smallest", "nearest")


@dataclass(frozen=True)
class EpisodeConfig:
    """One episode: the scene, what is asked for, and how the grasp is searched.

    Attributes:
        seed: scene, query and search seed; the same seed gives the same episode.
        object_split: ``"train"`` / ``"test"`` / ``"primitives"``.
        num_objects: objects on the table (0 allowed: the episode then fails at discovery, cleanly).
        query: ``"color"`` (the colour of an object drawn by the seed), ``"largest"``, ``"smallest"``,
            ``"nearest"`` (to the camera), or ``"color=<name>"`` for a fixed colour.
        search: grasp search method: ``"ucb"`` (GP-UCB, default), ``"ei"``, ``"random"`` (Monte-Carlo), ``"cem"``.
        budget: quality evaluations the search may spend.
        use_mask: search inside the target's mask (True) or over the whole image (False, ``--no-mask``).
        model: GQ-CNN checkpoint path (None: the shipped one).
        pregrasp_offset: metres the pre-grasp pose stands back from the grasp along the approach axis.
        lift_height: metres the object is lifted after closing.
        approach_speed: m/s of the straight-line approach and of the lift.
        grip_force: N per finger.
        video_dir: write an MP4/GIF of the episode into this folder (None: no video).
    """

    seed: int = 0
    object_split: str = "test"
    num_objects: int = 3
    query: str = "color"
    search: str = "ucb"
    budget: int = 50
    use_mask: bool = True
    model: str | None = None
    pregrasp_offset: float = 0.10
    lift_height: float = 0.20
    approach_speed: float = 0.10
    grip_force: float = 60.0
    video_dir: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError(f"EpisodeConfig.seed: expected an int >= 0, found {self.seed!r}")
        if self.search not in SEARCHES:
            raise ConfigError(f"EpisodeConfig.search: expected one of {SEARCHES}, found {self.search!r}")
        kind = self.query.split("=", 1)[0]
        if kind not in QUERY_KINDS:
            raise ConfigError(
                f"EpisodeConfig.query: expected one of {QUERY_KINDS} or 'color=<name>', found {self.query!r}"
            )
        if kind == "color" and "=" in self.query:
            from rtg.colors import COLOR_NAMES

            name = self.query.split("=", 1)[1]
            if name not in COLOR_NAMES:
                raise ConfigError(f"EpisodeConfig.query: unknown colour {name!r}; expected one of {COLOR_NAMES}")
        if not isinstance(self.budget, int) or self.budget < 1:
            raise ConfigError(f"EpisodeConfig.budget: expected an int >= 1, found {self.budget!r}")
        for name in ("pregrasp_offset", "lift_height", "approach_speed", "grip_force"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"EpisodeConfig.{name}: expected > 0, found {getattr(self, name)!r}")
        if not isinstance(self.num_objects, int) or self.num_objects < 0:
            raise ConfigError(f"EpisodeConfig.num_objects: expected an int >= 0, found {self.num_objects!r}")


@dataclass
class EpisodeResult:
    """What happened in one episode.

    Attributes:
        seed: the episode's seed.
        discovered: the selected detection has IoU >= 0.5 with the target's ground-truth mask.
        reached: the TCP ended within 1 cm / 5° of the pre-grasp pose without touching table or objects.
        grasped: the target is >= 10 cm above the table and held after 2 s.
        attempted: per stage, whether it ran (a failed stage ends the episode).
        failed_stage: the first stage that failed (None on success).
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
