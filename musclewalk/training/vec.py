"""The vectorised training environment of a run, built in stages so that a reward plugin can hook in.

:func:`build_training_env` = :func:`make_vec_env` (a ``DummyVecEnv`` / ``SubprocVecEnv`` of
``Monitor(RewardTermStats([plugin.env_wrapper](make_env(...))))`` workers) -> ``plugin.wrap_vec_env`` ->
:func:`wrap_normalization` (optional ``VecNormalize``, last, so a reward wrapper sees raw observations and
reward normalisation, if enabled, sees the plugin's reward).

Reward plugins (``TrainConfig.reward``; :data:`REWARD_PLUGINS` maps a name to ``"module:function"``): the
function is called as ``factory(config: TrainConfig, run_dir: Path, resume_from: Path | None) -> RewardPlugin``
(``resume_from``: the model file a resumed run continues from, so the plugin can reload its own state saved next
to it). ``'amp'`` is :func:`musclewalk.training.amp_plugin.reward_plugin`. A :class:`RewardPlugin` gives any of:
a per-worker ``gym`` wrapper (picklable, for SubprocVecEnv), a VecEnv wrapper, SB3 callbacks, and a
``save(model_path)`` called before every model file (checkpoint or final) is written; files it writes in
``checkpoints/`` named ``*_<steps>_steps.*`` are pruned with their checkpoint.
"""

from __future__ import annotations

import functools
import importlib
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from musclewalk.envs.make import make_env
from musclewalk.envs.run_folder import MONITOR_DIR
from musclewalk.envs.walk import WalkEnv
from musclewalk.training.config import TrainConfig

#: Per-step reward terms of ``WalkEnv``'s info (the env publishes them), logged to TensorBoard
#: (``reward_terms/<name>``) and, as episode means, to the Monitor CSV (``ep_<name>`` columns).
REWARD_TERMS: tuple[str, ...] = WalkEnv.LOGGED_TERMS
#: The Monitor CSV's extra columns.
MONITOR_KEYWORDS: tuple[str, ...] = tuple(f"ep_{k}" for k in REWARD_TERMS)


def logged_terms(env_id: str) -> tuple[str, ...]:
    """The per-step info terms logged for ``env_id``: its env class's ``LOGGED_TERMS`` (the exoskeleton task's
    own), else :data:`REWARD_TERMS`."""
    import musclewalk.envs  # noqa: F401  (registers the ids)

    try:
        entry = gym.spec(env_id).entry_point
    except gym.error.Error:
        return REWARD_TERMS
    cls = gym.envs.registration.load_env_creator(entry) if isinstance(entry, str) else entry
    return tuple(getattr(cls, "LOGGED_TERMS", REWARD_TERMS))

class TermMeans:
    """Running means of named scalar terms read from step infos: a missing, None or non-finite value is left
    out of its term's mean (NaN if a term was never seen)."""

    def __init__(self, terms: tuple[str, ...]) -> None:
        self.terms = terms
        self.sum = np.zeros(len(terms))
        self.n = np.zeros(len(terms))

    def reset(self) -> None:
        self.sum[:] = 0.0
        self.n[:] = 0.0

    def add(self, info: dict[str, Any]) -> None:
        for j, k in enumerate(self.terms):
            v = info.get(k)
            if v is not None:
                v = float(v)
                if math.isfinite(v):
                    self.sum[j] += v
                    self.n[j] += 1

    def means(self) -> dict[str, float]:
        return {k: float(self.sum[j] / self.n[j]) if self.n[j] else math.nan for j, k in enumerate(self.terms)}


class RewardTermStats(gym.Wrapper):
    """Adds the episode means of the reward terms to the info of an episode's last step (``ep_<term>``; a term
    missing on a step -- the raw terms on a ``sim_unstable`` step -- is left out of its mean, NaN if never seen;
    ``ep_sim_unstable`` is 1.0 if any step was unstable)."""

    def __init__(self, env: gym.Env, terms: tuple[str, ...] = REWARD_TERMS) -> None:
        super().__init__(env)
        self.terms = terms
        self._stats = TermMeans(terms)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._stats.reset()
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._stats.add(info)
        if terminated or truncated:
            for k, v in self._stats.means().items():
                info[f"ep_{k}"] = v
            if "sim_unstable" in self.terms:
                info["ep_sim_unstable"] = float(self._stats.sum[self.terms.index("sim_unstable")] > 0)
        return obs, reward, terminated, truncated, info


def _worker_env(config: TrainConfig, monitor_file: str | None,
                env_wrapper: Callable[[gym.Env], gym.Env] | None = None) -> gym.Env:
    """One worker: ``Monitor(RewardTermStats([env_wrapper](make_env(...))))`` (module level, so SubprocVecEnv
    can pickle it)."""
    from stable_baselines3.common.monitor import Monitor

    try:
        env = make_env(config.env_id, config.effective_env_kwargs(), max_episode_steps=config.max_episode_steps,
                       action_transform=config.action_transform)
    except TypeError as exc:  # unknown env kwargs
        raise ValueError(f"env_kwargs {config.env_kwargs}: {exc}") from exc
    if env_wrapper is not None:
        env = env_wrapper(env)
    terms = logged_terms(config.env_id)
    return Monitor(RewardTermStats(env, terms), monitor_file, info_keywords=tuple(f"ep_{k}" for k in terms))


def make_vec_env(config: TrainConfig, run_dir: str | os.PathLike[str] | None, *, seed: int | None = None,
                 session: str = "", env_wrapper: Callable[[gym.Env], gym.Env] | None = None) -> Any:
    """``config.n_envs`` Monitor-wrapped workers in a ``DummyVecEnv`` or ``SubprocVecEnv`` (``config.vec_env``),
    seeded with ``seed`` (default ``config.seed``; worker i gets seed + i). Monitor CSVs go to
    ``run_dir/monitor/<session><i>.monitor.csv`` (none if ``run_dir`` is None)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    mon = None if run_dir is None else Path(run_dir) / MONITOR_DIR
    if mon is not None:
        mon.mkdir(parents=True, exist_ok=True)
    fns: list[Callable[[], gym.Env]] = [
        functools.partial(_worker_env, config, None if mon is None else str(mon / f"{session}{i}"), env_wrapper)
        for i in range(config.n_envs)]
    venv = SubprocVecEnv(fns) if config.vec_env == "subproc" else DummyVecEnv(fns)
    venv.seed(config.seed if seed is None else seed)
    return venv


@dataclass
class RewardPlugin:
    """What a reward plugin adds to a run (every part optional; see the module docstring)."""

    env_wrapper: Callable[[gym.Env], gym.Env] | None = None
    wrap_vec_env: Callable[[Any], Any] | None = None
    callbacks: list[Any] = field(default_factory=list)
    save: Callable[[Path], object] | None = None


#: Reward plugins by ``TrainConfig.reward``, as ``"module:function"``; ``'imitation'`` and ``'goal'`` need none
#: (the env computes them; ``'goal'`` through ``env_kwargs``).
REWARD_PLUGINS: dict[str, str] = {"amp": "musclewalk.training.amp_plugin:reward_plugin"}


def reward_plugin(config: TrainConfig, run_dir: str | os.PathLike[str], resume_from: Path | None = None
                  ) -> RewardPlugin | None:
    """The plugin of ``config.reward`` (None for the env's own rewards)."""
    spec = REWARD_PLUGINS.get(config.reward)
    if spec is None:
        return None
    module, _, name = spec.partition(":")
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"reward {config.reward!r} needs {spec}(config, run_dir, resume_from) -> RewardPlugin, "
                         f"which is not available: {exc}") from exc
    return factory(config, Path(run_dir), resume_from)


def wrap_normalization(venv: Any, config: TrainConfig, stats: str | os.PathLike[str] | None = None) -> Any:
    """``VecNormalize`` when ``config`` uses it: fresh, or with the statistics saved at ``stats``; its statistics
    update as it steps unless ``config.freeze_obs_stats``."""
    if not config.uses_vecnormalize:
        return venv
    from stable_baselines3.common.vec_env import VecNormalize

    if stats is not None:
        from musclewalk.envs.run_folder import load_vecnormalize

        vn = load_vecnormalize(stats, venv)
    else:
        vn = VecNormalize(venv, norm_obs=True, norm_reward=config.normalize_reward, clip_obs=config.clip_obs,
                          gamma=config.gamma)
    vn.training = not config.freeze_obs_stats  # frozen: the statistics cloning sets stay as they are
    return vn


def build_training_env(config: TrainConfig, run_dir: str | os.PathLike[str], *, seed: int | None = None,
                       session: str = "", vecnormalize_stats: str | os.PathLike[str] | None = None,
                       plugin: RewardPlugin | None = None) -> Any:
    """The full training VecEnv: :func:`make_vec_env` -> ``plugin.wrap_vec_env`` -> :func:`wrap_normalization`."""
    venv = make_vec_env(config, run_dir, seed=seed, session=session,
                        env_wrapper=None if plugin is None else plugin.env_wrapper)
    try:
        if plugin is not None and plugin.wrap_vec_env is not None:
            venv = plugin.wrap_vec_env(venv)
        return wrap_normalization(venv, config, vecnormalize_stats)
    except BaseException:
        venv.close()
        raise
