import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import divrepro.envs  # noqa: F401  (registers the env)
from divrepro.envs.gridworld import (
    DECEPTIVE_REWARD,
    GridworldEnv,
    VecGridworld,
    default_max_steps,
    reward_map,
)


@pytest.mark.parametrize("reward", ["sparse", "deceptive"])
def test_check_env(reward):
    env = gym.make("divrepro/Gridworld-v0", size=12, reward=reward)
    check_env(env.unwrapped, skip_render_check=False)


def test_deceptive_block_matches_the_10x10_schematic():
    grid = reward_map(10, "deceptive")
    block = np.argwhere(grid == DECEPTIVE_REWARD)
    assert block.min(axis=0).tolist() == [2, 2] and block.max(axis=0).tolist() == [7, 7]
    assert len(block) == 36
    assert grid[9, 9] == 1.0 and grid[0, 0] == 0.0
    sparse = reward_map(10, "sparse")
    assert sparse.sum() == 1.0


def test_bad_settings_are_refused():
    with pytest.raises(ValueError):
        reward_map(1, "sparse")
    with pytest.raises(ValueError):
        reward_map(10, "dense")


def test_walls_goal_and_time_limit():
    env = GridworldEnv(size=3, reward="sparse", max_steps=5)
    obs, _ = env.reset(seed=0)
    assert obs.tolist() == [0, 0]
    obs, r, term, trunc, _ = env.step(0)  # north into the wall
    assert obs.tolist() == [0, 0] and r == 0.0 and not term and not trunc
    for a in (1, 1, 3):
        obs, r, term, trunc, _ = env.step(a)
    obs, r, term, trunc, _ = env.step(3)  # reaches (2, 2) on the 5th step
    assert obs.tolist() == [2, 2] and r == 1.0 and term and not trunc
    env.reset()
    for _ in range(5):
        obs, r, term, trunc, _ = env.step(0)
    assert trunc and not term


def test_deceptive_cell_ends_the_episode():
    env = GridworldEnv(size=10, reward="deceptive")
    env.reset()
    for a in (1, 1, 3):
        obs, r, term, _, _ = env.step(a)
    assert obs.tolist() == [2, 1] and not term
    obs, r, term, _, _ = env.step(3)
    assert obs.tolist() == [2, 2] and r == pytest.approx(0.01) and term


def test_vector_env_autoresets_and_counts_visits():
    env = VecGridworld(2, 4, "sparse", max_steps=3)
    env.reset()
    nxt, r, term, trunc, obs = env.step(np.array([1, 3]))
    assert nxt.tolist() == [[1, 0], [0, 1]] and not term.any()
    env.step(np.array([1, 3]))
    nxt, r, term, trunc, obs = env.step(np.array([1, 3]))
    assert trunc.all() and obs.tolist() == [[0, 0], [0, 0]]
    # start counted at reset and after the auto-reset, plus 3 entered cells
    first, second = env.visits.dense(0), env.visits.dense(1)
    assert first[0, 0] == 2 and first.sum() == 5
    assert second[0, 3] == 1 and second[0, 0] == 2 and second.sum() == 5


def test_visit_counts_are_sparse_and_fold_exactly_by_hand():
    from divrepro.envs.gridworld import VisitCounts

    v = VisitCounts(2, 1000, chunk=3)  # a million cells, a handful visited
    v.starts += 1
    for cells in ([[0, 1], [5, 5]], [[0, 1], [999, 999]], [[1, 1], [5, 5]], [[0, 1], [5, 5]]):
        v.add(np.array(cells))  # the 4th step lands after a fold (chunk 3)
    cells, counts = v.sparse(0)
    assert cells.tolist() == [0, 1, 1001] and counts.tolist() == [1, 3, 1]
    cells, counts = v.sparse(1)
    assert cells.tolist() == [0, 5005, 999_999] and counts.tolist() == [1, 3, 1]
    assert sum(a.nbytes for a in v.state()["cells"]) == 6 * 8  # follows the cells visited
    other = VisitCounts(2, 1000)
    other.load_state(v.state())
    assert [c.tolist() for c in other.state()["counts"]] == [[1, 3, 1], [1, 3, 1]]
    legacy = VisitCounts(1, 3)
    legacy.load_state({"visits": np.array([[[2, 0, 0], [0, 0, 1], [0, 0, 0]]])})
    assert legacy.dense(0).tolist() == [[2, 0, 0], [0, 0, 1], [0, 0, 0]]


def test_a_grid_too_large_for_the_machine_is_refused_with_the_memory_it_needs():
    from divrepro.envs.gridworld import check_size

    check_size(1000, memory=4 * 10**6)
    with pytest.raises(ValueError, match=r"needs 0\.0 GiB.*sizes up to 1,000 fit"):
        check_size(1001, memory=4 * 10**6)
    with pytest.raises(ValueError, match="931.3 GiB"):
        check_size(1_000_000, memory=24 * 2**30)


def test_default_time_limit():
    assert default_max_steps(50) == 200


def test_goal_moved_off_the_corner_pays_there_and_only_there():
    grid = reward_map(6, "sparse", goal=(5, 2))
    assert grid[5, 2] == 1.0 and grid[5, 5] == 0.0 and grid.sum() == 1.0
    env = VecGridworld(1, 3, "sparse", goal=(1, 0))
    env.reset()
    nxt, r, term, trunc, obs = env.step(np.array([1]))  # south onto the moved goal
    assert nxt.tolist() == [[1, 0]] and r.tolist() == [1.0] and term.all() and not trunc.any()
    for bad in [(0, 0), (6, 1), (-1, 2)]:
        with pytest.raises(ValueError, match="goal"):
            reward_map(6, "sparse", goal=bad)


@pytest.mark.parametrize("timeout_terminal", [False, True])
def test_time_out_is_truncation_or_termination(timeout_terminal):
    env = VecGridworld(2, 5, "sparse", max_steps=2, timeout_terminal=timeout_terminal)
    env.reset()
    env.step(np.array([0, 2]))  # into the walls: stay at the start
    _, r, term, trunc, obs = env.step(np.array([0, 2]))
    assert r.tolist() == [0.0, 0.0] and obs.tolist() == [[0, 0], [0, 0]]
    assert term.tolist() == [timeout_terminal] * 2 and trunc.tolist() == [not timeout_terminal] * 2
