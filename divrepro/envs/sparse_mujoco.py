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


class SparseReward:
    """Mixin for a MuJoCo env: the dense reward becomes 1 when ``reached(info)``, else 0.

    ``reached`` also records the measured quantity in ``info`` (the run logs it).
    """

    def __init__(self, threshold: float, **kwargs: Any) -> None:
        super().__init__(**kwargs)  # type: ignore[call-arg]
        self.threshold = threshold

    def reached(self, info: dict[str, Any]) -> bool:
        raise NotImplementedError

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, _dense, terminated, truncated, info = super().step(action)  # type: ignore[misc]
        return obs, float(self.reached(info)), terminated, truncated, info


class SparseHalfCheetahEnv(SparseReward, HalfCheetahEnv):
    def __init__(self, threshold: float = CHEETAH_THRESHOLD, **kwargs: Any) -> None:
        super().__init__(threshold, **kwargs)

    def reached(self, info: dict[str, Any]) -> bool:
        info["forward_distance"] = float(self.data.qpos[0] - self.init_qpos[0])
        return info["forward_distance"] > self.threshold


class SparseReacherEnv(SparseReward, ReacherEnv):
    def __init__(self, threshold: float = REACHER_THRESHOLD, **kwargs: Any) -> None:
        super().__init__(threshold, **kwargs)

    def reached(self, info: dict[str, Any]) -> bool:
        info["distance"] = float(-info["reward_dist"])
        return info["distance"] < self.threshold
