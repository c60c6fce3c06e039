"""Numbers printed in the paper, kept apart from anything we compute."""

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

METHOD_LABELS = {
    "dqn": "Vanilla-DQN",
    "noisy-dqn": "Noisy-DQN",
    "div-dqn": "Div-DQN",
    "div-dqn-linear": "Div-DQN (Linear)",
}
