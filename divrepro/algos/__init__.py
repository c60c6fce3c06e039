"""The learners, one cut per family: Config, losses and Learner in ``dqn.py``, ``ddpg.py`` and
``a2c.py``; the Trainer (collect, log, checkpoint) in ``dqn_trainer.py``, ``ddpg_trainer.py``
and ``a2c_trainer.py``; ``icm.py`` (curiosity) and ``cnn.py`` (the Atari networks)."""
