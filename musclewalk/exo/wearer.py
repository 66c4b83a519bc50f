"""The exoskeleton's wearer: the musculoskeletal model driven by its own controller.

A wearer is any behaviour policy with ``reset(env, rng)`` and ``act(obs) -> excitations``
(:class:`musclewalk.control.policy.Policy`), bound to the wearer's :class:`~musclewalk.envs.walk.WalkEnv` (the
model with its impairment and the device's cuffs). By spec string (``ExoWalkEnv(wearer=...)``):

- ``reflex:NAME`` or ``reflex:PATH``: the spinal-reflex walker (:class:`musclewalk.control.reflex.ReflexController`)
  of a parameter file; a bare ``NAME`` is a file of ``assets/controllers/`` (``reflex_2d_1.25_v2``).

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

from musclewalk.envs.config import WalkConfig
from musclewalk.model.assets import ASSETS_DIR

#: Controller parameter files by bare name.
CONTROLLERS_DIR = ASSETS_DIR / "controllers"
#: Seconds of healthy walking the reference effort is averaged over.
HEALTHY_EFFORT_SECONDS = 5.0
WEARER_KINDS = ("reflex",)


def controller_file(name_or_path: str) -> Path:
    """A controller parameter file: a path, or a bare name of ``assets/controllers/`` (``.json`` optional).

    Raises:
        FileNotFoundError: neither exists.
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    for cand in (CONTROLLERS_DIR / name_or_path, CONTROLLERS_DIR / f"{name_or_path}.json"):
        if cand.is_file():
            return cand
    raise FileNotFoundError(f"wearer controller {name_or_path!r}: no such file, and no {CONTROLLERS_DIR.name}/"
                            f"{name_or_path}.json among the packaged controllers")


def split_wearer(spec: str) -> tuple[str, str]:
    """``"reflex:NAME_OR_PATH"`` -> ``("reflex", "NAME_OR_PATH")``; ValueError naming the accepted forms."""
    kind, sep, rest = spec.partition(":")
    if not sep or kind not in WEARER_KINDS or not rest:
        raise ValueError(f"wearer {spec!r}: expected {' or '.join(k + ':NAME_OR_PATH' for k in WEARER_KINDS)}, "
                         "e.g. reflex:reflex_2d_1.25_v2")
    return kind, rest


def make_wearer(spec: str) -> Any:
    """The wearer's controller of a spec string (module docstring), not yet bound to an env."""
    from musclewalk.control.params import ReflexParams
    from musclewalk.control.reflex import ReflexController

    _, rest = split_wearer(spec)
    params = ReflexParams.load(controller_file(rest))
    return ReflexController(params)


def wearer_env_defaults(spec: str) -> dict[str, Any]:
    """The WalkConfig fields the wearer's controller was tuned with (its file's ``env_kwargs``)."""
    from musclewalk.control.params import ReflexParams

    _, rest = split_wearer(spec)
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
