"""Environments of the reproduction, registered with gymnasium on import."""

import gymnasium as gym

from divrepro.envs.gridworld import GridworldEnv, VecGridworld

if "divrepro/Gridworld-v0" not in gym.registry:
    gym.register(id="divrepro/Gridworld-v0", entry_point="divrepro.envs.gridworld:GridworldEnv")

__all__ = ["GridworldEnv", "VecGridworld"]
