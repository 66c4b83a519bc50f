"""The run folder of a phase 2 training run, and the environment every consumer of a run builds.

A run folder (``musclewalk act train --out RUN``) holds::

    RUN/config.json         the resolved TrainConfig (see musclewalk.training.config), the single record of
                            env id, env kwargs, encoder, seed and step counts
    RUN/versions.json       package, env id and version, git commit, library versions
    RUN/encoder/            a copy of the frozen encoder artifact (absent for the raw-observation variant)
    RUN/model.zip           the final SB3 PPO model
    RUN/vecnormalize.pkl    observation-normalisation statistics, when VecNormalize is used
    RUN/checkpoints/        ppo_<steps>_steps.zip (+ vecnormalize_<steps>_steps.pkl), written atomically
    RUN/monitor/            SB3 Monitor CSVs, one per worker
    RUN/tb/                 TensorBoard logs (every reward term)

:func:`make_env` is the one place that turns ``(env_id, env_kwargs)`` into the environment a policy sees
(the action transform included), so training, evaluation, data collection and rendering agree.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

CONFIG_FILE = "config.json"
VERSIONS_FILE = "versions.json"
MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
ENCODER_DIR = "encoder"
CHECKPOINT_DIR = "checkpoints"
MONITOR_DIR = "monitor"
TENSORBOARD_DIR = "tb"
_CKPT = re.compile(r"ppo_(\d+)_steps\.zip$")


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


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None, *, max_episode_steps: int | None = None,
             action_transform: str = "clip", render_mode: str | None = None) -> gym.Env:
    """``gymnasium.make(env_id, **env_kwargs)``, wrapped in :class:`ExcitationAction` when its actions are muscle
    excitations (``Box(0, 1)``); an env whose actions are already in ``Box(-1, 1)`` (the exoskeleton's normalised
    torques, ``musclewalk/ExoWalk2D-v0``) is returned as it is."""
    import musclewalk.envs  # noqa: F401  (registers the ids)

    kw = dict(env_kwargs or {})
    if max_episode_steps is not None:
        kw["max_episode_steps"] = max_episode_steps
    if render_mode is not None:
        kw["render_mode"] = render_mode
    env = gym.make(env_id, **kw)
    space = env.action_space
    if isinstance(space, spaces.Box) and np.all(space.low == -1.0) and np.all(space.high == 1.0):
        return env
    return ExcitationAction(env, action_transform)


def read_config(run_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """The run's resolved config as a dict (``RUN/config.json``)."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a musclewalk run folder: {CONFIG_FILE} is missing")
    return json.loads(path.read_text())


def checkpoints(run_dir: str | os.PathLike[str]) -> list[tuple[int, Path]]:
    """``(steps, path)`` of the run's checkpoints, oldest first."""
    d = Path(run_dir) / CHECKPOINT_DIR
    out = []
    for p in d.glob("ppo_*_steps.zip") if d.is_dir() else []:
        m = _CKPT.search(p.name)
        if m:
            out.append((int(m.group(1)), p))
    return sorted(out)


def vecnormalize_for(model_path: Path) -> Path:
    """The VecNormalize statistics saved with a model file (final model or a checkpoint)."""
    if model_path.name == MODEL_FILE:
        return model_path.with_name(VECNORMALIZE_FILE)
    return model_path.with_name(model_path.name.replace("ppo_", "vecnormalize_").replace(".zip", ".pkl"))


@dataclass
class LoadedRun:
    """A trained policy with what is needed to run it: ``model`` (SB3 PPO), the run's ``config`` dict and the
    observation normaliser (``obs_rms``-holding VecNormalize or None)."""

    run_dir: Path
    model: Any
    config: dict[str, Any]
    vecnormalize: Any | None
    model_path: Path

    @property
    def env_id(self) -> str:
        return str(self.config["env_id"])

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return dict(self.config.get("env_kwargs") or {})

    def make_env(self, **kw: Any) -> gym.Env:
        return make_env(self.env_id, self.env_kwargs, action_transform=self.config.get("action_transform", "clip"),
                        **kw)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the policy saw them in training (VecNormalize statistics, not updated)."""
        return self.vecnormalize.normalize_obs(obs) if self.vecnormalize is not None else obs

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        action, _ = self.model.predict(self.normalize(obs), deterministic=deterministic)
        return action


def load_run(run_dir: str | os.PathLike[str], checkpoint: str | os.PathLike[str] | None = None) -> LoadedRun:
    """Load the final model of ``run_dir`` (or its latest checkpoint if training did not finish, or the given
    ``checkpoint`` file) with its VecNormalize statistics."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    run = Path(run_dir)
    config = read_config(run)
    if checkpoint is not None:
        path = Path(checkpoint)
    elif (run / MODEL_FILE).is_file():
        path = run / MODEL_FILE
    else:
        ckpts = checkpoints(run)
        if not ckpts:
            raise FileNotFoundError(f"{run} has neither {MODEL_FILE} nor checkpoints")
        path = ckpts[-1][1]
    custom = None
    if (run / ENCODER_DIR).is_dir():  # point the frozen extractor at the run's own copy, wherever the run now is
        from musclewalk.training.config import policy_kwargs

        custom = {"policy_kwargs": policy_kwargs(config, (run / ENCODER_DIR).resolve())}
    model = PPO.load(path, device="cpu", custom_objects=custom)
    vn = None
    vpath = vecnormalize_for(path)
    if vpath.is_file():
        dummy = DummyVecEnv([lambda: make_env(config["env_id"], config.get("env_kwargs"),
                                              action_transform=config.get("action_transform", "clip"))])
        vn = VecNormalize.load(str(vpath), dummy)
        vn.training = False
        vn.norm_reward = False
    return LoadedRun(run, model, config, vn, path)
