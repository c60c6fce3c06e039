"""Thrower and Striker: our MJCF models behave as documented, and every method runs every task."""

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from gymnasium.utils.env_checker import check_env
from support import run_mujoco

import divrepro.envs  # noqa: F401
from divrepro.algos.ddpg import METHODS
from divrepro.envs.arm_tasks import BALL_RADIUS, FLOOR_Z
from divrepro.envs.state import env_state, load_env_state
from divrepro.sections import mujoco as mj

ARM_TASKS = ["divrepro/Thrower-v0", "divrepro/Striker-v0"]


@pytest.mark.parametrize("env_id", ARM_TASKS)
def test_arm_tasks_pass_check_env_and_render(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)  # "human" needs a display
    obs, _ = env.reset(seed=0)
    assert obs.shape == (23,) and env.action_space.shape == (7,)
    steps = 0
    truncated = False
    while not truncated:
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
        steps += 1
    assert steps == 100
    img = gym.make(env_id, render_mode="rgb_array")
    img.reset(seed=0)
    frame = img.render()
    assert frame.shape == (480, 480, 3) and frame.std() > 10  # a scene, not a blank image


def test_thrower_holds_the_ball_at_rest_and_scores_the_landing_point():
    env = gym.make("divrepro/Thrower-v0")
    obs, _ = env.reset(seed=3)
    tip, ball, goal = obs[14:17], obs[17:20], obs[20:23]
    assert np.linalg.norm(ball - tip) < 2 * BALL_RADIUS  # starts in the cup
    assert 1.2 <= goal[0] <= 1.7
    for _ in range(100):
        obs, r, *_, info = env.step(np.zeros(7))
    assert not info["landed"] and obs[19] > FLOOR_Z + 0.1  # still held after 5 s
    assert r == pytest.approx(-np.linalg.norm(obs[17:19] - obs[20:22]))
    # swing the shoulder hard: the ball flies out and lands; the reward then stays fixed
    env.reset(seed=3)
    act = np.zeros(7)
    act[0] = 2.0
    rewards, landed, landing = [], [], []
    for _ in range(100):
        obs, r, *_, info = env.step(act)
        rewards.append(r)
        landed.append(info["landed"])
        # minus the distance of the ball (where it is now) to the goal, in the floor plane
        landing.append(-float(np.linalg.norm(obs[17:19] - obs[20:22])))
    first = landed.index(True)
    # from the landing on, the reward is minus the landing point's distance to the goal (fixed)
    # plus the control cost of [2, 0, ...], -0.002 * 4
    assert landed[first:] == [True] * (100 - first) and first < 99
    assert rewards[first] == pytest.approx(landing[first] - 0.008)
    assert rewards[first:] == pytest.approx([landing[first] - 0.008] * (100 - first))
    assert landing[first] < -0.1 and landing[first - 1] != landing[first]


def test_striker_reward_by_hand():
    env = gym.make("divrepro/Striker-v0")
    obs, _ = env.reset(seed=1)
    obs, r, *_, info = env.step(np.zeros(7))
    tip, ball, goal = obs[14:17], obs[17:20], obs[20:23]
    near, dist = np.linalg.norm(ball - tip), np.linalg.norm(ball[:2] - goal[:2])
    assert not info["struck"]
    assert r == pytest.approx(-3.0 * dist - 0.5 * near)


def test_striker_after_the_strike_scores_the_closest_the_ball_came():
    """Once the tip came within 0.1 of the ball ("struck"), the distance term is the smallest
    ball-goal distance so far, not the current one."""
    env = gym.make("divrepro/Striker-v0")
    obs, _ = env.reset(seed=1)
    task = env.unwrapped
    arm_q, goal = obs[:7].copy(), obs[20:22].copy()
    task._place(arm_q, task._point("tip") + [0.05, 0.0, 0.0], goal)  # the ball at the tip
    obs, r, *_, info = env.step(np.zeros(7))
    assert info["struck"]
    closest = float(np.linalg.norm(obs[17:19] - goal))
    assert info["reward_dist"] == pytest.approx(-closest)
    far = np.r_[goal + [0.0, -1.0], FLOOR_Z + BALL_RADIUS]  # now 1.0 from the goal
    task._place(obs[:7], far, goal)
    obs, r, *_, info = env.step(np.zeros(7))
    now = float(np.linalg.norm(obs[17:19] - goal))
    near = float(np.linalg.norm(obs[17:20] - obs[14:17]))
    assert now > closest + 0.3 and info["struck"]
    assert info["reward_dist"] == pytest.approx(-closest)  # the minimum, not -now
    assert r == pytest.approx(3.0 * -closest - 0.5 * near)


@pytest.mark.parametrize("env_id", ARM_TASKS)
def test_arm_task_state_round_trips(env_id):
    a, b = gym.make(env_id), gym.make(env_id)
    a.reset(seed=0)
    b.reset(seed=5)
    acts = np.random.default_rng(0).uniform(-2, 2, size=(60, 7))
    for act in acts[:30]:
        a.step(act)
    load_env_state(b, env_state(a))
    for act in acts[30:]:
        ra, rb = a.step(act), b.step(act)
        assert np.array_equal(ra[0], rb[0]) and ra[1] == rb[1] and ra[4] == rb[4]


@pytest.mark.parametrize("task", list(mj.TASKS))
def test_every_method_runs_every_task_at_the_smoke_budget(task, tmp_path):
    for method in METHODS:
        out = run_mujoco(tmp_path, task, method, [0], "smoke")
        assert out[0].status == "trained"
        rows = pd.read_csv(out[0].path / "progress.csv")
        budget = mj.SECTION.resolve_steps("smoke", task, None)
        assert rows["step"].max() <= budget and len(rows) >= 1


def test_bench_mujoco_runs_and_prints_a_table():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "divrepro.cli.app", "bench", "mujoco",
                        "--steps", "50",
                        "--warmup", "64", "--seeds", "1", "--method", "ddpg-ou", "--no-sb3"],
                       capture_output=True, text=True, timeout=300, env={
                           **__import__("os").environ, "COLUMNS": "200"})
    assert r.returncode == 0, r.stderr
    assert "divrepro ddpg-ou" in r.stdout and "steps/s" in r.stdout


def test_striker_do_nothing_return_by_hand():
    """Held still, the arm leaves the ball where it lies: each of the 100 steps scores about
    -(3 d + 0.5 n), d the ball's distance to the goal and n its distance to the arm's tip
    (the cup) at reset."""
    from divrepro.envs.reference import episode_return, reference_returns

    env = gym.make("divrepro/Striker-v0")
    u = env.unwrapped
    for seed in range(3):
        env.reset(seed=seed)
        ball = u._point("ball")
        by_hand = -100 * (3 * u._goal_distance(ball) + 0.5 * np.linalg.norm(ball - u._point("tip")))
        assert episode_return(env, seed, "zero", None) == pytest.approx(by_hand, rel=5e-3)
    # uniform actions pay the control cost (0.1 |a|^2, E|a|^2 = 7 * 4/3 on +-2): about -93 more
    zero, uniform = reference_returns(env, "zero", 5), reference_returns(env, "uniform", 5)
    assert zero.shape == uniform.shape == (5,) and uniform.mean() < zero.mean() - 50
