"""DDPGConfig.actions: Baselines' action space ("every action is in [-1, 1]", scaled by the
bound for the env) against the env's own units, on Pendulum, whose bounds are +-2."""

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from divrepro.algos.ddpg import DDPGConfig
from divrepro.algos.ddpg_trainer import DDPGTrainer, action_bounds


class _Halved(gym.ActionWrapper):
    """Pendulum driven from [-1, 1]: the env gets 2a (exact in floating point)."""

    def __init__(self) -> None:
        super().__init__(gym.make("Pendulum-v1"))
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        return 2.0 * action


class _Recorder(gym.Wrapper):
    """Pendulum that keeps every action it is sent."""

    def __init__(self) -> None:
        super().__init__(gym.make("Pendulum-v1"))
        self.sent: list[np.ndarray] = []

    def step(self, action):
        self.sent.append(np.array(action))
        return self.env.step(action)


def _rows(cfg: DDPGConfig, make_env) -> pd.DataFrame:
    trainer = DDPGTrainer(cfg, make_env, [0])
    trainer.run()
    trainer.close()
    return pd.DataFrame(trainer.rows[0]).drop(columns="wall_time")


@pytest.mark.parametrize("method", ["ddpg-div-dis", "ddpg-ou", "ddpg-param"])
def test_unit_actions_make_a_run_blind_to_the_envs_action_scale(method):
    """Under ``unit`` a +-2 task and the same task driven from [-1, 1] are one run, bit for
    bit: Eq. 6's D, alpha's Eq. 8 steps, OU's sigma and parameter noise's distance all read
    [-1, 1]. Under ``env`` D on the +-2 task is 4x, so Eq. 8 moves alpha otherwise."""
    cfg = DDPGConfig(method=method, total_steps=600, learning_starts=100, rollout_steps=50,
                     train_steps=25)
    scaled, unit = _rows(cfg, lambda: gym.make("Pendulum-v1")), _rows(cfg, _Halved)
    assert len(scaled) == 3
    pd.testing.assert_frame_equal(scaled, unit)
    if method == "ddpg-div-dis":
        env_units = _rows(DDPGConfig(**{**cfg.__dict__, "actions": "env"}),
                          lambda: gym.make("Pendulum-v1"))
        assert not env_units["distance_mean"].equals(unit["distance_mean"])


def test_a_unit_bound_task_is_one_run_under_both_readings():
    """On bounds of +-1 the two readings are the same arithmetic (so the runs before the
    reading existed stand as ``unit`` runs)."""
    cfg = DDPGConfig(method="ddpg-div-dis", total_steps=400, learning_starts=100,
                     rollout_steps=50, train_steps=25)
    env_units = DDPGConfig(**{**cfg.__dict__, "actions": "env"})
    pd.testing.assert_frame_equal(_rows(cfg, _Halved), _rows(env_units, _Halved))


@pytest.mark.parametrize("actions, factor", [("unit", 2.0), ("env", 1.0)])
def test_the_replay_keeps_the_learners_units_and_the_env_gets_them_scaled(actions, factor):
    cfg = DDPGConfig(method="ddpg-ou", total_steps=100, learning_starts=100, actions=actions)
    env = _Recorder()
    trainer = DDPGTrainer(cfg, lambda: env, [0])
    for _ in range(40):
        trainer.advance()
    stored = trainer.replay.actions[0, :40]
    assert trainer.act_max == 2.0 / factor  # the saturation test's bound, in the same units
    assert np.abs(stored).max() <= (1.0 if actions == "unit" else 2.0)
    np.testing.assert_array_equal(np.stack(env.sent), stored * factor)
    trainer.close()


def test_action_bounds_by_hand():
    box = gym.spaces.Box(np.array([-2.0, -0.4]), np.array([2.0, 0.4]), dtype=np.float32)
    low, high, scale = action_bounds(box, "unit")
    assert low.tolist() == [-1, -1] and high.tolist() == [1, 1]
    assert scale.tolist() == pytest.approx([2.0, 0.4])
    low, high, scale = action_bounds(box, "env")
    assert high.tolist() == pytest.approx([2.0, 0.4]) and scale is None
    assert action_bounds(gym.spaces.Box(-1.0, 1.0, (3,)), "unit")[2] is None  # x 1 skipped
    with pytest.raises(ValueError, match="symmetric"):
        action_bounds(gym.spaces.Box(0.0, 1.0, (2,)), "unit")
    with pytest.raises(ValueError, match="actions"):
        DDPGConfig(actions="raw")
