"""The exoskeleton's wearer: the musculoskeletal model driven by its own controller.

A wearer is any behaviour policy with ``reset(env, rng)`` and ``act(obs) -> excitations``
(:class:`musclewalk.control.policy.Policy`), bound to the wearer's :class:`~musclewalk.envs.walk.WalkEnv` (the
model with its impairment and the device's cuffs). By spec string (``ExoWalkEnv(wearer=...)``):

- ``reflex:NAME`` or ``reflex:PATH``: the spinal-reflex walker (:class:`musclewalk.control.reflex.ReflexController`)
  of a parameter file; a bare ``NAME`` is a file of ``assets/controllers/`` (``reflex_2d_1.25_v2``).
- ``sb3:RUN``: a trained walking policy (an ``act train`` run folder on a ``Walk*`` env, raw or with its frozen
  encoder), acting deterministically on the wearer's observation through its run's VecNormalize statistics;
  its excitations are its actions mapped as in training (:class:`musclewalk.envs.make.ExcitationAction`).
  The wearer's env options start from the run's ``env_kwargs`` (the phase observation it was trained with), and
  the run's model and physics must be the exo task's.

The wearer's *healthy effort* (:func:`healthy_effort`) is what the assistance is measured against: the mean sum
of squared activations per control step of the same controller on the unimpaired model without the device,
walking from the reference gait at phase 0 for :data:`HEALTHY_EFFORT_SECONDS`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from musclewalk.control.params import controller_file
from musclewalk.envs.config import WalkConfig

#: Seconds of healthy walking the reference effort is averaged over.
HEALTHY_EFFORT_SECONDS = 5.0
WEARER_KINDS = ("reflex", "sb3")


def split_wearer(spec: str) -> tuple[str, str]:
    """``"reflex:NAME_OR_PATH"`` -> ``("reflex", "NAME_OR_PATH")``; ValueError naming the accepted forms."""
    from musclewalk.control.policy import split_policy_spec

    return split_policy_spec(spec, WEARER_KINDS, "wearer", "NAME_OR_PATH",
                             "reflex:reflex_2d_1.25_v2 or sb3:runs/walk2d")


class PolicyWearer:
    """A trained walking policy (``sb3:RUN``) as the wearer's controller: ``act(obs)`` maps the wearer's
    observation (shape ``(296,)`` or ``(298,)`` with the phase, as the run was trained) to excitations in [0, 1]
    (shape ``(22,)``, float32), deterministically."""

    name = "sb3"

    def __init__(self, run_dir: str) -> None:
        from musclewalk.envs.run_folder import load_run

        if not Path(run_dir).is_dir():
            raise FileNotFoundError(f"wearer sb3:{run_dir}: no such run folder")
        self.run = load_run(run_dir)
        self.transform = self.run.action_transform

    def reset(self, env: Any, rng: Any = None) -> None:
        size = env.unwrapped.observation_layout.size
        want = self.run.observation_size
        if size != want:
            raise ValueError(f"wearer sb3:{self.run.run_dir} was trained on {want}-dim observations; the wearer's "
                             f"env gives {size} (phase_observation must match the run's env_kwargs)")

    def act(self, obs: Any) -> Any:
        a = np.asarray(self.run.predict(np.asarray(obs)[None, :], deterministic=True)[0], dtype=np.float64)
        u = 0.5 * (np.tanh(a) + 1.0) if self.transform == "tanh" else 0.5 * (np.clip(a, -1.0, 1.0) + 1.0)
        return u.astype(np.float32)


def make_wearer(spec: str) -> Any:
    """The wearer's controller of a spec string (module docstring), not yet bound to an env."""
    kind, rest = split_wearer(spec)
    if kind == "sb3":
        return PolicyWearer(rest)
    from musclewalk.control.params import ReflexParams
    from musclewalk.control.reflex import ReflexController

    params = ReflexParams.load(controller_file(rest))
    return ReflexController(params)


def wearer_env_defaults(spec: str) -> dict[str, Any]:
    """The WalkConfig fields the wearer's controller was tuned or trained with (a parameter file's
    ``env_kwargs``; a run's ``env_kwargs``, with its env id's model and physics)."""
    kind, rest = split_wearer(spec)
    if kind == "sb3":
        import musclewalk.envs as envs
        from musclewalk.envs.run_folder import read_run_config

        cfg = read_run_config(rest)
        if cfg.env_id not in envs.ENV_IDS:
            raise ValueError(f"wearer sb3:{rest}: trained on {cfg.env_id}, not a walking env "
                             f"({', '.join(envs.ENV_IDS)})")
        return {**envs.ENV_IDS[cfg.env_id], **cfg.env_kwargs}
    from musclewalk.control.params import ReflexParams

    return dict(ReflexParams.load(controller_file(rest)).env_kwargs)


@functools.lru_cache(maxsize=16)
def healthy_effort(spec: str, walk: WalkConfig, seconds: float = HEALTHY_EFFORT_SECONDS) -> float:
    """The wearer's healthy effort (module docstring): mean ``sum(activation^2)`` per control step of the
    controller ``spec`` on ``walk`` without impairment and device, from the reference at phase 0 (cached per
    process).

    Raises:
        RuntimeError: the healthy wearer falls within 1 s, so there is no gait to measure.
    """
    from musclewalk.envs.walk import WalkEnv

    env = WalkEnv(replace(walk, impairment=None, device=None))
    try:
        ctrl = make_wearer(spec)
        obs, _ = env.reset(seed=0, options={"phase": 0.0})
        ctrl.reset(env)
        efforts = []
        for _ in range(int(round(seconds / env.dt))):
            obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
            if info.get("sim_unstable") or terminated:
                break
            efforts.append(info["effort"])
    finally:
        env.close()
    if len(efforts) * env.dt < 1.0:
        raise RuntimeError(f"wearer {spec!r} falls within {len(efforts) * env.dt:.2f} s unimpaired on {walk.model}; "
                           "pass healthy_effort explicitly")
    value = float(np.mean(efforts))
    if not (math.isfinite(value) and value > 0):
        raise RuntimeError(f"wearer {spec!r}: healthy effort {value} is not positive")
    return value
