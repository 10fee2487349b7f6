"""One reach-to-grasp episode from the stages: discover → plan → reach → grasp (see :func:`run_episode`)."""

from rtg.pipeline.config import STAGES, EpisodeConfig, EpisodeResult
from rtg.pipeline.episode import ground_truth_target, run_episode
from rtg.pipeline.execute import GraspExecution, choose_jaw_orientation, execute_grasp

__all__ = [
    "EpisodeConfig",
    "EpisodeResult",
    "STAGES",
    "run_episode",
    "ground_truth_target",
    "execute_grasp",
    "GraspExecution",
    "choose_jaw_orientation",
]
