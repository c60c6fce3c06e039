"""Environments of the reproduction, registered with gymnasium on import."""

import gymnasium as gym

from divrepro.envs.gridworld import GridworldEnv, VecGridworld

_REGISTRY = {
    "divrepro/Gridworld-v0": ("divrepro.envs.gridworld:GridworldEnv", None),
    "divrepro/SparseHalfCheetah-v0": ("divrepro.envs.sparse_mujoco:SparseHalfCheetahEnv", 1000),
    "divrepro/SparseReacher-v0": ("divrepro.envs.sparse_mujoco:SparseReacherEnv", 50),
    "divrepro/Thrower-v0": ("divrepro.envs.arm_tasks:ThrowerEnv", 100),
    "divrepro/Striker-v0": ("divrepro.envs.arm_tasks:StrikerEnv", 100),
}
for _id, (_entry, _steps) in _REGISTRY.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_entry, max_episode_steps=_steps)

__all__ = ["GridworldEnv", "VecGridworld"]
