"""Gymnasium environments; ``rtg/ReachToGrasp-v0`` is registered when :mod:`rtg` is imported."""

from __future__ import annotations

__all__ = ["register_envs", "ENV_ID"]

ENV_ID = "rtg/ReachToGrasp-v0"


def register_envs() -> None:
    """Register ``rtg/ReachToGrasp-v0`` with gymnasium (idempotent)."""
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="rtg.envs.reach_to_grasp:ReachToGraspEnv")
