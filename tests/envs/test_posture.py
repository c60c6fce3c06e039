"""The half-cheetah's torso orientation (envs/posture.py) against hand values."""

import math

import gymnasium as gym
import numpy as np
import pytest

import divrepro.envs  # noqa: F401
from divrepro.envs.posture import has_torso, on_back, torso_pitch, wrap_angle


@pytest.mark.parametrize("angle, wrapped", [(0.0, 0.0), (1.0, 1.0), (-math.pi, math.pi),
                                            (math.pi, math.pi), (2 * math.pi + 0.5, 0.5),
                                            (-3 * math.pi / 2, math.pi / 2)])
def test_wrap_angle_by_hand(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)


@pytest.mark.parametrize("pitch, back", [(0.0, False), (1.5, False), (-1.5, False),
                                         (1.6, True), (-1.6, True), (math.pi, True)])
def test_on_back_is_more_than_a_quarter_turn_from_upright(pitch, back):
    assert on_back(pitch) is back


@pytest.mark.parametrize("env_id", ["HalfCheetah-v5", "divrepro/SparseHalfCheetah-v0"])
@pytest.mark.parametrize("rooty, pitch", [(0.3, 0.3), (2 * np.pi + 3.0, 3.0), (-2.0, -2.0)])
def test_the_cheetahs_pitch_turns_its_torso_upside_down(env_id, rooty, pitch):
    """Set the rooty hinge by hand: the pitch reads it wrapped, and "on its back" is exactly
    the torso's own z-axis pointing down in the world (MuJoCo's xmat, not our index)."""
    env = gym.make(env_id)
    env.reset(seed=0)
    assert has_torso(env)
    model = env.unwrapped
    qpos, qvel = model.init_qpos.copy(), model.init_qvel.copy()
    qpos[model.model.joint("rooty").qposadr[0]] = rooty
    model.set_state(qpos, qvel)
    assert torso_pitch(env) == pytest.approx(pitch)
    torso_up_z = model.data.body("torso").xmat[8]  # world z of the torso's z-axis
    assert on_back(torso_pitch(env)) is bool(torso_up_z < 0)


def test_other_tasks_have_no_torso_columns():
    assert not has_torso(gym.make("divrepro/SparseReacher-v0"))
