"""Sec. 4.3, Atari 2600: the DQN family (dqn.py) and the A2C family (a2c.py) of Figs. 3 and 4."""
