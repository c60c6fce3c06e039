"""The sparse MuJoCo tasks of Sec. 4.4, on gymnasium's v5 models.

- SparseHalfCheetah: reward 1 on every step the torso is more than 15.0 (the paper's threshold)
  ahead of where it started, else 0.
- SparseReacher: reward 1 on every step the fingertip is within 0.05 of the target, else 0
  (the paper gives no threshold; 0.05 is a bit more than the target's radius of 0.009 plus the
  fingertip's 0.01, so the arm must really touch it).
Episode lengths are the dense tasks' (1,000 and 50 steps, set at registration).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv
from gymnasium.envs.mujoco.reacher_v5 import ReacherEnv

CHEETAH_THRESHOLD = 15.0
REACHER_THRESHOLD = 0.05


class SparseHalfCheetahEnv(HalfCheetahEnv):
    def __init__(self, threshold: float = CHEETAH_THRESHOLD, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.threshold = threshold

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, _dense, terminated, truncated, info = super().step(action)
        progress = float(self.data.qpos[0] - self.init_qpos[0])
        info["forward_distance"] = progress
        return obs, float(progress > self.threshold), terminated, truncated, info


class SparseReacherEnv(ReacherEnv):
    def __init__(self, threshold: float = REACHER_THRESHOLD, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.threshold = threshold

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, _dense, terminated, truncated, info = super().step(action)
        distance = float(-info["reward_dist"])
        info["distance"] = distance
        return obs, float(distance < self.threshold), terminated, truncated, info
