"""The bench modules outside `divrepro bench` run, at tiny sizes, and print what they say."""

import sys


def test_atari_ensemble_bench_runs(capsys):
    from divrepro.bench import atari_ensemble

    atari_ensemble.main([2])
    out = capsys.readouterr().out
    assert "one seed:" in out and "2 seeds: 2 separate updates" in out


def test_atari_replay_memory_bench_fills_and_samples(capsys):
    from divrepro.bench import atari_replay_memory

    atari_replay_memory.main(3_000)
    out = capsys.readouterr().out
    assert "capacity 3,000 transitions" in out and "frames" in out and "peak RSS" in out


def test_checkpoint_overhead_bench_runs(capsys, monkeypatch):
    from divrepro.bench import checkpoint_overhead

    monkeypatch.setattr(sys, "argv", ["x", "--steps", "400", "--seeds", "1", "--every", "200",
                                      "--repeats", "1"])
    checkpoint_overhead.main()
    out = capsys.readouterr().out
    assert "no checkpoints" in out and "every 200" in out and "every 1000" in out


def test_checkpoint_memory_bench_saves_and_loads(capsys):
    import json

    from divrepro.bench import checkpoint_memory

    checkpoint_memory.main(["--task", "HalfCheetah", "--seeds", "1", "--rows", "300",
                            "--capacity", "1000"])
    got = json.loads(capsys.readouterr().out)
    assert got["filled_bytes"] == 300 * (4 * 2 * 17 + 4 * 6 + 4 + 4)  # HalfCheetah: 17 / 6
    assert got["file_bytes"] > got["filled_bytes"]  # the networks besides (dominant here)
    assert {"save_peak_x_filled", "load_peak_x_filled"} <= set(got)
