"""The torso's posture: evidence for the paper's deceptive cases (Sec. 4.4).

Humanoid: the paper's baseline "learns to lean forward for rewards, but at an angle that makes
it easily fall down". The humanoid's torso height is ``qpos[2]`` (the episode ends below 1.0,
a fall) and its lean the angle between the torso's up axis and the vertical, from the free
joint's quaternion ``qpos[3:7]``; :data:`HUMANOID_COLUMNS` are their means over an episode.

The paper motivates Div-DDPG with HalfCheetah's local optimum, where the agent "flips on its
back and wiggles". The torso's pitch is the model's ``rooty`` hinge (``qpos[2]``; radians,
0 upright, unbounded as it turns over); the torso is *on its back* when the pitch, wrapped to
(-pi, pi], is more than pi/2 away from upright.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv
from gymnasium.envs.mujoco.humanoid_v5 import HumanoidEnv

POSTURE_COLUMNS = ("torso_pitch", "on_back_share")
HUMANOID_COLUMNS = ("torso_height", "torso_lean")


def is_humanoid(env: gym.Env) -> bool:
    return isinstance(env.unwrapped, HumanoidEnv)


def humanoid_posture(env: gym.Env) -> tuple[float, float]:
    """(torso height, lean in radians from upright) of a humanoid now."""
    qpos = env.unwrapped.data.qpos  # type: ignore[attr-defined]
    return float(qpos[2]), torso_lean(qpos[3:7])


def torso_lean(quat: np.ndarray) -> float:
    """The angle between a body's up axis and the world's vertical, for the unit quaternion
    (w, x, y, z): arccos of R[2, 2] = 1 - 2 (x^2 + y^2)."""
    w, x, y, z = (float(q) for q in quat)
    return float(np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0)))


def has_torso(env: gym.Env) -> bool:
    """Whether ``env`` is a half-cheetah (dense or sparse), the one model with this torso."""
    return isinstance(env.unwrapped, HalfCheetahEnv)


def wrap_angle(angle: float) -> float:
    """``angle`` (radians) wrapped to (-pi, pi]."""
    wrapped = float(np.mod(angle + np.pi, 2 * np.pi) - np.pi)
    return np.pi if wrapped == -np.pi else wrapped


def torso_pitch(env: gym.Env) -> float:
    """The torso's pitch now, wrapped to (-pi, pi]; 0 is upright, +-pi upside down."""
    return wrap_angle(float(env.unwrapped.data.joint("rooty").qpos[0]))  # type: ignore[attr-defined]


def on_back(pitch: float) -> bool:
    """Whether a wrapped pitch has the torso on its back (more than 90 degrees from upright)."""
    return abs(pitch) > np.pi / 2
