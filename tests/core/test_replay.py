"""The replays past their capacity: the ring overwrites the oldest transitions, and sampling
reads only stored ones (every paper budget wraps the buffer)."""

import numpy as np

from divrepro.core.replay import EnsembleReplay


def test_ensemble_replay_wraps_and_samples_only_what_it_holds():
    replay = EnsembleReplay(2, capacity=5, obs_dim=1, n_actions=2)
    for t in range(8):  # transitions 0..7 into 5 slots: 5, 6, 7 overwrite 0, 1, 2
        obs = np.array([[t], [100 + t]], dtype=np.float32)
        replay.add(obs, np.array([t % 2, 1]), np.array([float(t), 0.0]), obs + 1,
                   np.array([False, True]), np.full((2, 2), float(t)))
    assert replay.size == 5 and replay.ptr == 3
    np.testing.assert_array_equal(replay.obs[0, :, 0], [5, 6, 7, 3, 4])
    np.testing.assert_array_equal(replay.obs[1, :, 0], [105, 106, 107, 103, 104])
    # uniforms in [0, 1) map onto the 5 held rows; each member reads its own rows
    batch = replay.sample(np.array([[0.0, 0.2, 0.5, 0.99], [0.0, 0.2, 0.5, 0.99]]))
    np.testing.assert_array_equal(batch["obs"][0, :, 0].numpy(), [5, 6, 7, 4])
    np.testing.assert_array_equal(batch["obs"][1, :, 0].numpy(), [105, 106, 107, 104])
    np.testing.assert_array_equal(batch["rewards"][0].numpy(), [5, 6, 7, 4])
    np.testing.assert_array_equal(batch["q_prior"][0, :, 0].numpy(), [5, 6, 7, 4])
    assert batch["terminated"][1].all() and not batch["terminated"][0].any()


def test_frame_replay_past_capacity_samples_only_whole_stacks():
    """Frames 0..9 of one episode into 6 slots (stack 2): slots keep frames 4..9; a sample is
    never the newest state (no successor) nor frame 4 (its earlier frame 3 is overwritten),
    and every stack is two consecutive frames."""
    from divrepro.core.frame_replay import FrameReplay

    replay = FrameReplay(6, (1,), stack=2, n_actions=2)
    for t in range(10):
        replay.add_state(np.array([[max(t - 1, 0)], [t]], dtype=np.uint8), first=t == 0)
        replay.record(t % 2, float(t), False, np.full(2, float(t)))
    assert replay.size == 6 and replay.ptr == 4
    batch = replay.sample(np.random.default_rng(0), 400)
    last = batch["obs"][0, :, 1, 0].numpy()
    assert set(last.tolist()) == {5, 6, 7, 8}
    np.testing.assert_array_equal(batch["obs"][0, :, 0, 0].numpy(), last - 1)
    np.testing.assert_array_equal(batch["next_obs"][0, :, 1, 0].numpy(), last + 1)
    np.testing.assert_array_equal(batch["rewards"][0].numpy(), last)
    np.testing.assert_array_equal(batch["q_prior"][0, :, 0].numpy(), last)
