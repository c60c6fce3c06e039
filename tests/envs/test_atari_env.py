"""Atari's conventions where they take effect: what AtariVectorEnv is given (and what it then
produces), and life loss and reward clipping inside both learners, on an env whose rewards
and lives are known."""

import gymnasium as gym
import numpy as np
import pytest

from divrepro.algos import a2c, a2c_trainer, dqn_trainer
from divrepro.envs import atari
from divrepro.sections.atari import SECTION


def test_atari_vector_env_gets_the_recorded_conventions(monkeypatch):
    """The kwargs reaching ale-py's AtariVectorEnv, against what config.json records and the
    Nature-DQN conventions REPRODUCE.md states (the sticky-actions probability recorded is
    the one passed)."""
    import ale_py.vector_env as vector_env

    seen = {}

    class Spy(vector_env.AtariVectorEnv):
        def __init__(self, game, num_envs, **kwargs):
            seen.update(game=game, num_envs=num_envs, **kwargs)
            super().__init__(game, num_envs, **kwargs)

    monkeypatch.setattr(vector_env, "AtariVectorEnv", Spy)
    env = atari.make_env("Freeway", 2)
    spec = SECTION.env_spec("Freeway", SECTION.options())
    assert seen["game"] == "freeway" and seen["num_envs"] == 2
    assert seen["repeat_action_probability"] == spec["sticky_actions"] == 0.0
    assert seen["frameskip"] == spec["frame_skip"] == 4
    assert {k: seen[k] for k in ("stack_num", "img_height", "img_width", "grayscale", "maxpool",
                                 "noop_max", "episodic_life", "reward_clipping",
                                 "use_fire_reset")} == {
        "stack_num": 4, "img_height": 84, "img_width": 84, "grayscale": True, "maxpool": True,
        "noop_max": 30, "episodic_life": False, "reward_clipping": False,
        "use_fire_reset": True}
    obs, _ = env.reset(seed=0)
    assert obs.shape == (2, 4, 84, 84) and obs.dtype == np.uint8
    env.close()


def test_a_seeded_reset_forgets_what_came_before():
    """The trainers reset their env with their own seed, so make_env leaves it unreset: one
    reset is enough only if a seeded reset leaves the games as that seed makes them, whether
    the env is fresh or has been reset and stepped before."""
    fresh = atari.make_env("Freeway", 2)
    used = atari.make_env("Freeway", 2)
    used.reset(seed=0)
    for _ in range(30):
        used.step(np.array([1, 2]))
    a, _ = fresh.reset(seed=7)
    b, _ = used.reset(seed=7)
    assert np.array_equal(a, b)
    for t in range(40):
        act = np.array([t % 3, (t + 1) % 3])
        a, ra, *_ = fresh.step(act)
        b, rb, *_ = used.step(act)
        assert np.array_equal(a, b) and np.array_equal(ra, rb), t
    fresh.close()
    used.close()


def test_a_freeway_game_lasts_its_fixed_time_at_frame_skip_4():
    """Freeway's game is 2 min 16 s (8,160-8,200 frames at 60 Hz): about 2,050 agent steps at
    frame skip 4, and a reward is a crossing (1 point, unclipped)."""
    env = atari.make_env("Freeway", 1)
    env.reset(seed=0)
    steps, total = 0, 0.0
    while True:
        _, r, term, trunc, _ = env.step(np.array([1]))  # UP: crossings score
        steps, total = steps + 1, total + float(r[0])
        if term[0] or trunc[0]:
            break
    env.close()
    assert 2_030 <= steps <= 2_060 and total >= 5 and float(total).is_integer()


class FakeAtari(gym.vector.VectorEnv):
    """Frames of zeros; every step pays 5.0 (a clipped learner sees 1.0); a life is lost at
    each env's 4th step, the game ends at its 10th (then starts again: SAME_STEP)."""

    def __init__(self, num_envs: int) -> None:
        self.num_envs = num_envs
        self.single_observation_space = gym.spaces.Box(0, 255, (4, 84, 84), np.uint8)
        self.single_action_space = gym.spaces.Discrete(3)
        self.t = 0

    def reset(self, seed=None, options=None):
        self.t = 0
        return np.zeros((self.num_envs, 4, 84, 84), np.uint8), {"lives": np.full(self.num_envs, 3)}

    def step(self, actions):
        self.t += 1
        t = (self.t - 1) % 10 + 1
        lives = np.full(self.num_envs, 3 if t < 4 else 2)
        done = np.full(self.num_envs, t == 10)
        obs = np.zeros((self.num_envs, 4, 84, 84), np.uint8)
        return obs, np.full(self.num_envs, 5.0), done, np.zeros(self.num_envs, bool), {
            "lives": np.where(done, 3, lives)}

    def close(self):
        pass


def test_a2c_clips_rewards_and_ends_a_life_but_logs_the_whole_game():
    cfg = a2c.A2CConfig(method="a2c", total_steps=10**6, num_envs=2, n_steps=5)
    trainer = a2c_trainer.A2CTrainer(cfg, lambda n: FakeAtari(n), 0)
    first, second = trainer.rollout(), trainer.rollout()
    rewards = np.concatenate([first["rewards"], second["rewards"]])
    dones = np.concatenate([first["dones"], second["dones"]])
    assert (rewards == 1.0).all()  # sign(5.0)
    # the life lost at step 4 (index 3) ends the n-step return there; the game at step 10
    assert dones[:, 0].tolist() == [0, 0, 0, 1, 0, 0, 0, 0, 0, 1]
    assert np.concatenate([first["firsts"], second["firsts"]])[:, 0].tolist() == [0] * 9 + [1]
    # one episode per env, its whole unclipped return across both lives
    assert [(r["return"], r["length"]) for r in trainer.rows[0]] == [(50.0, 10)] * 2
    unclipped = a2c_trainer.A2CTrainer(
        a2c.A2CConfig(method="a2c", total_steps=10**6, num_envs=2, clip_rewards=False,
                      life_loss_terminal=False), lambda n: FakeAtari(n), 0).rollout()
    assert (unclipped["rewards"] == 5.0).all() and unclipped["dones"].sum() == 0


@pytest.mark.parametrize("method", ["dqn", "div-dqn-dis"])
def test_dqn_clips_rewards_and_stores_a_life_loss_as_terminal(method):
    from support import atari_dqn_config

    cfg = atari_dqn_config(method=method, total_steps=100, learning_starts=1_000,
                           buffer_size=100)
    trainer = dqn_trainer.FrameDQNTrainer(cfg, lambda: FakeAtari(1), 0)
    for step in range(10):
        trainer.collect(step)
    assert trainer.replay.rewards[:10].tolist() == [1.0] * 10
    assert trainer.replay.dones[:10].tolist() == [0, 0, 0, 1, 0, 0, 0, 0, 0, 1]
    assert [(r["return"], r["length"]) for r in trainer.rows[0]] == [(50.0, 10)]
