"""tables/machines.md: which CPU and numerics made each results directory's runs."""

from pathlib import Path

import pandas as pd

from divrepro.report.load import Run
from divrepro.report.machines import UNRECORDED, machine_of, machines_frame


def _run(path: str, numerics: dict | None) -> Run:
    spec = {"section": "mujoco", "env": {"task": "HalfCheetah"}, "method": "ddpg-ou", "seed": 0}
    run = Run(Path(path), spec, pd.DataFrame(), {})
    if numerics is not None:
        run.meta["numerics"] = numerics
    return run


def test_two_cpus_under_one_model_name_are_told_apart_by_family_and_isa():
    old = _run("results/a/mujoco/HalfCheetah/ddpg-ou/seed-0", None)
    avx2 = _run("results/a/mujoco/HalfCheetah/ddpg-ou/seed-1",
                {"cpu": "AMD EPYC", "isa": "AVX2", "flags": ["avx2"], "mode": "native"})
    zen4 = _run("results/b/mujoco/HalfCheetah/ddpg-ou/seed-0",
                {"cpu": "AMD EPYC", "family": "25/17", "isa": "AVX512",
                 "flags": ["avx2", "avx512f", "avx512_bf16"], "mode": "native"})
    assert machine_of(old) == (UNRECORDED, UNRECORDED)
    assert machine_of(avx2) == ("AMD EPYC (torch AVX2)", "native")
    assert machine_of(zen4) == ("AMD EPYC (family/model 25/17, torch AVX512, avx512f, "
                                "avx512_bf16)", "native")
    df = machines_frame([old, avx2, zen4], [Path("results")]).set_index("results directory")
    assert df.loc["results/a", "runs"] == 2 and df.loc["results/b", "runs"] == 1
    assert "AMD EPYC (torch AVX2) (1)" in df.loc["results/a", "CPUs (runs)"]
