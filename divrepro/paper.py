"""The paper's layout and the numbers it prints, kept apart from anything we compute.

Imports nothing: the report reads the layout here without loading a learner.
"""

# Sec. 4.2: the gridworld's sides, its methods, and Table 1's three columns.
GRIDWORLD_SIZES = (50, 100, 200)
GRIDWORLD_METHODS = ("dqn", "noisy-dqn", "div-dqn", "div-dqn-linear")
TABLE1_METHODS = ("dqn", "noisy-dqn", "div-dqn")

# Table 1: average reward over the last ten episodes, one value per (reward, size, method).
TABLE1: dict[tuple[str, int, str], float] = {
    ("deceptive", 50, "dqn"): 0.010,
    ("deceptive", 100, "dqn"): 0.010,
    ("deceptive", 200, "dqn"): 0.010,
    ("deceptive", 50, "noisy-dqn"): 0.009,
    ("deceptive", 100, "noisy-dqn"): 0.004,
    ("deceptive", 200, "noisy-dqn"): 0.010,
    ("deceptive", 50, "div-dqn"): 0.202,
    ("deceptive", 100, "div-dqn"): 0.604,
    ("deceptive", 200, "div-dqn"): 0.208,
    ("sparse", 50, "dqn"): 0.300,
    ("sparse", 100, "dqn"): 0.100,
    ("sparse", 200, "dqn"): 0.000,
    ("sparse", 50, "noisy-dqn"): 0.400,
    ("sparse", 100, "noisy-dqn"): 0.200,
    ("sparse", 200, "noisy-dqn"): 0.000,
    ("sparse", 50, "div-dqn"): 1.000,
    ("sparse", 100, "div-dqn"): 1.000,
    ("sparse", 200, "div-dqn"): 1.000,
}

# Sec. 4.4's sparse tasks: budgets read off Fig. 5's x-axes (the text gives none).
MUJOCO_SPARSE_STEPS: dict[str, int] = {"SparseHalfCheetah": 200_000, "SparseReacher": 100_000}

# Fig. 5 (a)-(e), the dense tasks, in the paper's panel order; their budget from its x-axes.
MUJOCO_DENSE_TASKS = ("Humanoid", "HalfCheetah", "Pusher", "Thrower", "Striker")
# the tasks (ours, gymnasium v5's) whose action bounds are +-1, where DDPGConfig.actions'
# two readings are one run (sections/mujoco.py, report/load.py; tested against the envs)
UNIT_BOUND_TASKS = ("HalfCheetah", "SparseReacher", "SparseHalfCheetah")


def recorded_actions(task: str, agent: dict) -> str | None:
    """The learner's action space a MuJoCo run's config.json (its ``agent``) implies: the one
    it records, else ``env`` off +-1 bounds (every run before 2026-12-21 23:13 learnt in the
    env's units), None on a +-1 task, where the two readings are one run."""
    return agent.get("actions", None if task in UNIT_BOUND_TASKS else "env")
MUJOCO_DENSE_STEPS = 1_000_000

# Sec. 4.3's Atari budget in agent steps: 40M frames (the x-axes of Figs. 3-4 run to 10M).
ATARI_PAPER_STEPS = 10_000_000

METHOD_LABELS = {
    "dqn": "Vanilla-DQN",
    "noisy-dqn": "Noisy-DQN",
    "div-dqn": "Div-DQN",
    "div-dqn-linear": "Div-DQN (Linear)",
    "div-dqn-dis": "Div-DQN (Dis)",
    "curiosity-dqn": "Curiosity-DQN",
    "a2c": "Vanilla-A2C",
    "noisy-a2c": "Noisy-A2C",
    "curiosity-a2c": "Curiosity-A2C",
    "div-a2c-pro": "Div-A2C (Pro)",
    "div-a2c-rea": "Div-A2C (Rea)",
    "ddpg-ou": "DDPG (OU Noise)",
    "ddpg-param": "DDPG (Param Noise)",
    "ddpg-div-linear": "DDPG (Div-Linear)",
    "ddpg-div-dis": "DDPG (Div-Dis)",
}

# Human and random reference scores (Badia et al. 2020, as rliable's Atari tables) for
# human-normalised scores: (score - random) / (human - random).
ATARI_REFERENCE = {
    "Alien": (227.8, 7127.7), "BankHeist": (14.2, 753.1), "Enduro": (0.0, 860.5),
    "Freeway": (0.0, 29.6), "Frostbite": (65.2, 4334.7), "MontezumaRevenge": (0.0, 4753.3),
    "Qbert": (163.9, 13455.0), "Venture": (0.0, 1187.5),
}
