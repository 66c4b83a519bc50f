"""The one place every environment a policy sees is built: ``(env_id, env_kwargs)`` -> wrapped gymnasium env.

:func:`make_env` is what training, evaluation, data collection, the exoskeleton's wearer and rendering all call,
so they agree on the env and on how a policy's actions reach the muscles (:class:`ExcitationAction`).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import musclewalk.envs  # noqa: F401  (registers the ids; importing this module has run it already)


class ExcitationAction(gym.ActionWrapper):
    """Policy actions in ``Box(-1, 1)`` mapped onto muscle excitations in [0, 1].

    ``transform="clip"``: ``u = (a + 1) / 2``; SB3 clips the Gaussian sample to [-1, 1] first, so excitations
    saturate at 0 and 1. ``transform="tanh"`` (the study's squashing): ``u = (tanh(a) + 1) / 2`` on an
    unbounded ``Box(-inf, inf)``-like range ``[-bound, bound]`` (``bound`` 5: tanh(5) = 0.9999).
    """

    def __init__(self, env: gym.Env, transform: str = "clip", bound: float = 5.0) -> None:
        super().__init__(env)
        if transform not in ("clip", "tanh"):
            raise ValueError(f"action transform must be 'clip' or 'tanh', got {transform!r}")
        self.transform = transform
        n = env.action_space.shape[0]  # type: ignore[index]
        hi = 1.0 if transform == "clip" else bound
        self.action_space = spaces.Box(-hi, hi, (n,), np.float32)

    def action(self, action: Any) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        return 0.5 * (np.tanh(a) + 1.0) if self.transform == "tanh" else 0.5 * (a + 1.0)


#: The config class of each environment class (``entry_point`` of its registration): what its ``env_kwargs`` are
#: checked with (:func:`check_env_kwargs`), imported by name only when asked for.
_CONFIG_CLASSES = {"musclewalk.envs.walk:WalkEnv": "musclewalk.envs.config:WalkConfig",
                   "musclewalk.exo.env:ExoWalkEnv": "musclewalk.exo.env:ExoConfig",
                   "musclewalk.control.residual:ResidualWalkEnv": "musclewalk.control.residual:ResidualConfig"}


def check_env_id(env_id: Any, source: str, field: str = "env_id") -> str:
    """``env_id`` if it is a registered gymnasium id, else a ValueError naming ``source`` (a file), ``field`` and
    the musclewalk ids."""
    from musclewalk.envs import ENV_IDS, EXO_ENV_IDS, RESIDUAL_ENV_IDS

    known = f"musclewalk's: {', '.join([*ENV_IDS, *EXO_ENV_IDS, *RESIDUAL_ENV_IDS])}"
    if not isinstance(env_id, str) or not env_id:
        raise ValueError(f"{source}: field {field!r} is {env_id!r}, expected a registered environment id ({known})")
    try:
        gym.spec(env_id)
    except gym.error.Error as exc:
        raise ValueError(f"{source}: field {field!r} is {env_id!r}, not a registered environment ({exc}; "
                         f"{known})") from None
    return env_id


def check_env_kwargs(env_id: str, env_kwargs: Any, source: str, field: str = "env_kwargs") -> None:
    """Raise a ValueError naming ``source``, ``field`` and what is wrong unless ``env_kwargs`` are keyword arguments
    the env ``env_id`` (registered: :func:`check_env_id`) accepts: its config (``WalkConfig``, ``ExoConfig``) is
    built from them as ``gymnasium.make`` would (an unknown field, a value of the wrong type or out of range, a
    missing impairment or wearer file), without building the env."""
    import importlib

    check_env_id(env_id, source)
    if not isinstance(env_kwargs, dict) or not all(isinstance(k, str) for k in env_kwargs):
        raise ValueError(f"{source}: field {field!r} is {env_kwargs!r}, expected a JSON object of gymnasium.make "
                         "arguments")
    spec = gym.spec(env_id)
    target = _CONFIG_CLASSES.get(str(spec.entry_point))
    if target is None:
        return
    from musclewalk.configs import check_field_types
    from musclewalk.envs.config import WalkConfig

    module, name = target.split(":")
    cls = getattr(importlib.import_module(module), name)
    try:
        check_field_types(cls, env_kwargs)
        if cls is not WalkConfig:  # an exoskeleton task's wearer takes WalkConfig fields too
            check_field_types(WalkConfig, env_kwargs)
        cls.from_kwargs(**{**spec.kwargs, **env_kwargs})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{source}: field {field!r} is not valid for {env_id}: {exc}") from None


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None, *, max_episode_steps: int | None = None,
             action_transform: str = "clip", render_mode: str | None = None) -> gym.Env:
    """``gymnasium.make(env_id, **env_kwargs)``, wrapped in :class:`ExcitationAction` when its actions are muscle
    excitations (``Box(0, 1)``); an env whose actions are already in ``Box(-1, 1)`` (the exoskeleton's normalised
    torques, ``musclewalk/ExoWalk2D-v0``) is returned as it is."""
    kw = dict(env_kwargs or {})
    if max_episode_steps is not None:
        kw["max_episode_steps"] = max_episode_steps
    if render_mode is not None:
        kw["render_mode"] = render_mode
    try:
        env = gym.make(env_id, **kw)
    except gym.error.Error as exc:  # an id that is not registered (NameNotFound, VersionNotFound, ...)
        raise ValueError(f"env_id {env_id!r}: {exc}") from None
    space = env.action_space
    if isinstance(space, spaces.Box) and np.all(space.low == -1.0) and np.all(space.high == 1.0):
        return env
    return ExcitationAction(env, action_transform)
