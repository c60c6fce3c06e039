"""Learning on a tiny problem a correct agent must solve, through the Atari code path (the frame
DQN and the A2C trainer on CartPole). Apart from test_atari.py so that pytest-xdist's
--dist loadfile can run these slow tests beside it, not after it."""

import numpy as np
import pytest
import torch
from support import atari_dqn_config

from divrepro.algos import a2c, a2c_trainer, dqn_trainer
from divrepro.core.precision import cpu_has_native_bf16
from divrepro.envs.atari import make_env

# Learning under bf16 is checked where bf16 is cheap (a GPU, or a CPU with bf16 instructions);
# on an AVX2-only CPU it is emulated, 7x slower, and test_atari.py's dtype test covers it instead.
BF16_IS_CHEAP = torch.cuda.is_available() or cpu_has_native_bf16()
PRECISIONS_TO_LEARN = ["fp32", pytest.param("bf16", marks=pytest.mark.skipif(
    not BF16_IS_CHEAP, reason="bf16 is emulated on this CPU (7x slower): the dtype test "
    "test_bf16_runs_the_training_passes_in_bfloat16 checks it here"))]


@pytest.mark.parametrize("precision", PRECISIONS_TO_LEARN)
def test_a2c_learns_cartpole_through_the_atari_code_path(precision):
    cfg = a2c.A2CConfig(method="a2c", total_steps=60_000, num_envs=8, precision=precision)
    trainer = a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), 0)
    trainer.run()
    returns = [r["return"] for r in trainer.rows[0]]
    assert np.mean(returns[-20:]) > 150, returns[-20:]  # random play: about 22


@pytest.mark.parametrize("precision", PRECISIONS_TO_LEARN)
def test_dqn_learns_cartpole_through_the_atari_code_path(precision):
    # an update every second step: 5,500 updates reach 246-264 on seeds 0 and 1 (the AMD EPYC
    # 23/1, AVX2), where 20,000 steps at one update a step cost the suite twice the time
    cfg = atari_dqn_config(method="dqn", total_steps=12_000, learning_starts=1_000, lr=1e-3,
                             train_freq=2, target_update=500, buffer_size=20_000, eps_final=0.02,
                             precision=precision)
    trainer = dqn_trainer.FrameDQNTrainer(cfg, lambda: make_env("CartPole-v1", 1), 0)
    trainer.run()
    returns = [r["return"] for r in trainer.rows[0]]
    assert np.mean(returns[-20:]) > 120, returns[-20:]  # random play: about 22
