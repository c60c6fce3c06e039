"""The half-cheetah's torso orientation: evidence for the paper's deceptive case (Sec. 4.4).

The paper motivates Div-DDPG with HalfCheetah's local optimum, where the agent "flips on its
back and wiggles". The torso's pitch is the model's ``rooty`` hinge (``qpos[2]``; radians,
0 upright, unbounded as it turns over); the torso is *on its back* when the pitch, wrapped to
(-pi, pi], is more than pi/2 away from upright.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv

POSTURE_COLUMNS = ("torso_pitch", "on_back_share")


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
