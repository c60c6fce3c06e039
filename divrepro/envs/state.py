"""What a gymnasium env needs to continue exactly from a checkpoint: physics, clock, RNG."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def _time_limit(env: gym.Env) -> Any:
    w = env
    while not hasattr(w, "_elapsed_steps") and hasattr(w, "env"):
        w = w.env
    return w


def env_state(env: gym.Env) -> dict[str, Any]:
    """What a MuJoCo (or classic-control) env needs to continue exactly: physics, clock, RNG."""
    u = env.unwrapped
    out: dict[str, Any] = {"elapsed": getattr(_time_limit(env), "_elapsed_steps", None),
                           "rng": u.np_random.bit_generator.state}
    if hasattr(u, "model") and hasattr(u, "data"):
        import mujoco

        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        phys = np.empty(mujoco.mj_stateSize(u.model, spec))
        mujoco.mj_getState(u.model, u.data, phys, spec)
        out["physics"] = phys
        if hasattr(u, "task_state"):
            out["task"] = u.task_state()
    elif hasattr(u, "state"):
        out["state"] = np.array(u.state, copy=True)
        out["last_u"] = getattr(u, "last_u", None)
    else:
        raise TypeError(f"cannot checkpoint {type(u).__name__}: not a MuJoCo env")
    return out


def load_env_state(env: gym.Env, st: dict[str, Any]) -> None:
    u = env.unwrapped
    if st["elapsed"] is not None:
        _time_limit(env)._elapsed_steps = st["elapsed"]
    u.np_random.bit_generator.state = st["rng"]
    if "physics" in st:
        import mujoco

        mujoco.mj_setState(u.model, u.data, st["physics"], mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(u.model, u.data)
        if "task" in st:
            u.load_task_state(st["task"])
    else:
        u.state = np.array(st["state"], copy=True)
        u.last_u = st["last_u"]
