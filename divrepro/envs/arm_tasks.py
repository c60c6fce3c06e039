"""Thrower and Striker (Sec. 4.4): 7-DoF arm tasks that gymnasium dropped, on our own MJCF models.

Both use the arm in ``assets/arm7_body.xml`` (gravity-compensated, joint springs holding a rest
pose, a cup at the hand), 100-step episodes, ``frame_skip`` 5 on a 0.01 s timestep (dt 0.05 s),
actions in [-2, 2]^7. Observation (23,): arm joint angles (7), joint velocities (7), cup centre
``tip`` (3), ball centre (3), goal centre (3).

- Thrower: the ball starts in the cup; the goal disc lies on the floor 1.2-1.7 m away.
  Reward: -||p - g||_xy - 0.002 ||a||^2, where p is where the ball first touched the floor
  (its current position until it has landed) and g the goal.
- Striker: the ball lies on the table; the goal disc is further away on the table. Reward:
  3 r_dist + 0.5 r_near - 0.1 ||a||^2 with r_near = -||ball - tip|| and r_dist = -||ball - g||_xy,
  or, once the cup has come within 0.1 of the ball ("struck"), -(the smallest ball-goal distance
  so far). The weights are old Gym's Striker-v2's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box

ASSETS = Path(__file__).parent / "assets"
ARM_JOINTS = 7
BALL_RADIUS = 0.035
FLOOR_Z = -0.4
CAMERA = {"distance": 3.0, "elevation": -30.0, "azimuth": 150.0, "lookat": np.array([0.8, 0, -0.3])}


class _ArmTask(MujocoEnv, utils.EzPickle):
    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 20}
    xml: str = ""

    def __init__(self, frame_skip: int = 5, **kwargs: Any) -> None:
        utils.EzPickle.__init__(self, frame_skip, **kwargs)
        obs_space = Box(low=-np.inf, high=np.inf, shape=(23,), dtype=np.float64)
        MujocoEnv.__init__(self, str(ASSETS / self.xml), frame_skip, observation_space=obs_space,
                           default_camera_config=CAMERA, **kwargs)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}
        self._ball_qpos = self.model.jnt_qposadr[self.model.joint("ball").id]
        self._ball_qvel = self.model.jnt_dofadr[self.model.joint("ball").id]

    def _point(self, name: str) -> np.ndarray:
        return (self.data.site(name).xpos if name == "tip" else self.data.body(name).xpos).copy()

    def _get_obs(self) -> np.ndarray:
        return np.concatenate([self.data.qpos[:ARM_JOINTS], self.data.qvel[:ARM_JOINTS],
                               self._point("tip"), self._point("ball"), self._point("goal")])

    def _place(self, arm_q: np.ndarray, ball_xyz: np.ndarray, goal_xy: np.ndarray) -> None:
        self.data.mocap_pos[0] = [goal_xy[0], goal_xy[1], FLOOR_Z + 0.001]
        qpos, qvel = self.init_qpos.copy(), np.zeros(self.model.nv)
        qpos[:ARM_JOINTS] = arm_q
        b = self._ball_qpos
        qpos[b:b + 3], qpos[b + 3:b + 7] = ball_xyz, [1.0, 0.0, 0.0, 0.0]
        self.set_state(qpos, qvel)

    def _goal_distance(self, p: np.ndarray) -> float:
        return float(np.linalg.norm(p[:2] - self._point("goal")[:2]))

    def task_state(self) -> dict[str, Any]:
        """Episode bookkeeping outside MuJoCo's state (for exact resume)."""
        return {}

    def load_task_state(self, st: dict[str, Any]) -> None:
        pass


class ThrowerEnv(_ArmTask):
    xml = "thrower.xml"

    def reset_model(self) -> np.ndarray:
        arm_q = self.np_random.uniform(-0.005, 0.005, size=ARM_JOINTS)
        goal = np.array([self.np_random.uniform(1.2, 1.7), self.np_random.uniform(-0.4, 0.4)])
        self._place(arm_q, np.zeros(3), goal)
        # the ball goes into the cup wherever the (slightly perturbed) arm holds it
        self._place(arm_q, self._point("tip") + [0.0, 0.0, BALL_RADIUS + 0.001], goal)
        self._landing: np.ndarray | None = None
        return self._get_obs()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.do_simulation(action, self.frame_skip)
        ball = self._point("ball")
        if self._landing is None and ball[2] < FLOOR_Z + BALL_RADIUS + 0.005:
            self._landing = ball
        where = self._landing if self._landing is not None else ball
        reward_dist = -self._goal_distance(where)
        reward_ctrl = -0.002 * float(np.square(action).sum())
        info = {"reward_dist": reward_dist, "reward_ctrl": reward_ctrl,
                "landed": self._landing is not None}
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward_dist + reward_ctrl, False, False, info

    def task_state(self) -> dict[str, Any]:
        return {"landing": None if self._landing is None else self._landing.copy()}

    def load_task_state(self, st: dict[str, Any]) -> None:
        self._landing = None if st["landing"] is None else np.array(st["landing"])


class StrikerEnv(_ArmTask):
    xml = "striker.xml"
    STRIKE_DISTANCE = 0.1

    def reset_model(self) -> np.ndarray:
        arm_q = self.np_random.uniform(-0.01, 0.01, size=ARM_JOINTS)
        ball = np.array([0.55, -0.2]) + self.np_random.uniform(-0.05, 0.05, size=2)
        goal = np.array([self.np_random.uniform(0.9, 1.3), self.np_random.uniform(0.0, 0.5)])
        self._place(arm_q, np.array([ball[0], ball[1], FLOOR_Z + BALL_RADIUS]), goal)
        self._struck, self._min_dist = False, np.inf
        return self._get_obs()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.do_simulation(action, self.frame_skip)
        ball = self._point("ball")
        near = float(np.linalg.norm(ball - self._point("tip")))
        dist = self._goal_distance(ball)
        self._struck = self._struck or near < self.STRIKE_DISTANCE
        self._min_dist = min(self._min_dist, dist)
        reward_dist = -(self._min_dist if self._struck else dist)
        reward_near, reward_ctrl = -near, -float(np.square(action).sum())
        reward = 3.0 * reward_dist + 0.5 * reward_near + 0.1 * reward_ctrl
        info = {"reward_dist": reward_dist, "reward_near": reward_near,
                "reward_ctrl": reward_ctrl, "struck": self._struck}
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, False, False, info

    def task_state(self) -> dict[str, Any]:
        return {"struck": self._struck, "min_dist": self._min_dist}

    def load_task_state(self, st: dict[str, Any]) -> None:
        self._struck, self._min_dist = bool(st["struck"]), float(st["min_dist"])

