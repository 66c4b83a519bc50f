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

Reading a run back checks every file at the boundary (:func:`load_run`, :func:`check_model_file`,
:func:`load_vecnormalize`): a missing file is a FileNotFoundError, a truncated or mismatched one a ValueError,
both naming the file and what was expected. A run whose config says it used VecNormalize needs the statistics
saved with its model file, and one whose config names an encoder needs its own copy in ``RUN/encoder``: neither
is silently run without (unnormalised observations, or the encoder at the path stored in the model file).

A run's environment is :func:`musclewalk.envs.make.make_env` of its config (:meth:`LoadedRun.make_env`);
``make_env`` and ``ExcitationAction`` are re-exported here for compatibility, their home is
:mod:`musclewalk.envs.make`.
"""

from __future__ import annotations

import json
import logging
import os
import pickle
import re
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from musclewalk.envs.make import ExcitationAction, make_env  # noqa: F401  (re-exported for compatibility)

CONFIG_FILE = "config.json"
VERSIONS_FILE = "versions.json"
MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
ENCODER_DIR = "encoder"
CHECKPOINT_DIR = "checkpoints"
MONITOR_DIR = "monitor"
TENSORBOARD_DIR = "tb"
_CKPT = re.compile(r"ppo_(\d+)_steps\.zip$")
#: The members of a model file written by SB3's ``save`` that loading needs.
_MODEL_MEMBERS = ("data", "policy.pth")
_MODEL_EXPECTED = "a zip with 'data' and 'policy.pth', as PPO.save writes it"
_VECNORMALIZE_EXPECTED = "a pickled stable_baselines3 VecNormalize, as VecNormalize.save writes it"

logger = logging.getLogger(__name__)


def read_config(run_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """The run's resolved config as a dict (``RUN/config.json``); a missing file, bad JSON or a non-object is an
    error naming it."""
    from musclewalk.configs import read_json_object

    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a musclewalk run folder: {CONFIG_FILE} is missing")
    config = read_json_object(path, "run config")
    if not isinstance(config.get("env_id", ""), str):
        raise ValueError(f"{path}: field 'env_id' is {config['env_id']!r}, expected a gymnasium id")
    return config


def config_uses_vecnormalize(config: Mapping[str, Any], source: str | os.PathLike[str] = CONFIG_FILE) -> bool | None:
    """Whether a run's config dict says its observations went through VecNormalize: ``obs_normalization``
    resolved as :class:`~musclewalk.training.config.TrainConfig` does (``"auto"``: VecNormalize without an
    encoder). None where the config does not record ``obs_normalization`` (a run folder not written by
    ``act train``): then the statistics are used if they are there. ``source`` names the config in errors."""
    mode = config.get("obs_normalization")
    if mode is None:
        return None
    if mode == "auto":
        return not config.get("encoder")
    if mode not in ("vecnormalize", "none"):
        raise ValueError(f"{source}: field 'obs_normalization' is {mode!r}, expected 'vecnormalize' or 'none'")
    return mode == "vecnormalize"


def check_model_file(path: str | os.PathLike[str]) -> int:
    """Check that ``path`` is a complete SB3 model file and return its ``num_timesteps``.

    Complete: a zip archive holding ``data`` and ``policy.pth`` whose every member passes its CRC check, ``data``
    being a JSON object with an integer ``num_timesteps``. Nothing is unpickled and no model is built.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: it is truncated, not a zip, a member is corrupt or missing; the message names the file.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"model file {p} does not exist")
    try:
        with zipfile.ZipFile(p) as z:
            names = set(z.namelist())
            corrupt = z.testzip()
            raw = z.read("data") if "data" in names else None
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, zlib.error, NotImplementedError) as exc:
        raise ValueError(f"{p}: not a readable model file (expected {_MODEL_EXPECTED}): {exc}") from exc
    if corrupt is not None:
        raise ValueError(f"{p}: member {corrupt!r} is corrupt (CRC mismatch; expected {_MODEL_EXPECTED})")
    missing = [m for m in _MODEL_MEMBERS if m not in names]
    if missing or raw is None:
        raise ValueError(f"{p}: member(s) {missing} missing (expected {_MODEL_EXPECTED})")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{p}: member 'data' is not JSON (expected {_MODEL_EXPECTED}): {exc}") from exc
    steps = data.get("num_timesteps") if isinstance(data, dict) else None
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 0:
        raise ValueError(f"{p}: member 'data' records no integer 'num_timesteps' (got {steps!r})")
    return steps


def read_vecnormalize(path: str | os.PathLike[str]) -> Any:
    """The ``VecNormalize`` saved at ``path``, without an environment (set one with ``set_venv``, or use
    :func:`load_vecnormalize`): the pickle must hold a VecNormalize whose observation statistics are finite
    and fit its observation space.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: it is truncated, not such a pickle, or its statistics are malformed; the message names it.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"VecNormalize statistics {p} do not exist (expected {_VECNORMALIZE_EXPECTED})")
    try:
        with open(p, "rb") as f:
            vn = pickle.load(f)
    except Exception as exc:  # an unpickler meeting a damaged file raises almost anything
        raise ValueError(f"{p}: not a readable VecNormalize statistics file (expected {_VECNORMALIZE_EXPECTED}): "
                         f"{type(exc).__name__}: {exc}") from exc
    if not isinstance(vn, VecNormalize):
        raise ValueError(f"{p}: holds a {type(vn).__name__}, expected {_VECNORMALIZE_EXPECTED}")
    rms = getattr(vn, "obs_rms", None)
    shape = getattr(getattr(vn, "observation_space", None), "shape", None)
    for name in ("mean", "var"):
        a = getattr(rms, name, None)
        if isinstance(a, np.ndarray) and (not np.isfinite(a).all() or (shape is not None and a.shape != shape)):
            raise ValueError(f"{p}: observation statistics 'obs_rms.{name}' have shape {a.shape} (expected "
                             f"{shape}) or non-finite values")
    return vn


def load_vecnormalize(path: str | os.PathLike[str], venv: Any) -> Any:
    """``VecNormalize.load(path, venv)`` with the file checked (:func:`read_vecnormalize`) and its observation
    shape compared with ``venv``'s: a ValueError naming the file instead of a pickle or assertion error."""
    vn = read_vecnormalize(path)
    ours = getattr(vn.observation_space, "shape", None)
    theirs = getattr(venv.observation_space, "shape", None)
    if ours != theirs:
        raise ValueError(f"{path}: VecNormalize statistics of {ours} observations, the environment's are {theirs} "
                         f"(statistics of another env or env_kwargs?)")
    try:
        vn.set_venv(venv)
    except (AssertionError, ValueError) as exc:
        raise ValueError(f"{path}: these VecNormalize statistics do not fit the environment: {exc}") from exc
    return vn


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
    ``checkpoint`` file) with its VecNormalize statistics.

    Every file is checked first: ``config.json`` (:func:`read_config`), the model file
    (:func:`check_model_file`), the run's encoder copy ``RUN/encoder`` where the config names an encoder (its
    artifact is validated when the policy is built) and the VecNormalize statistics saved with the model file
    (:func:`vecnormalize_for`) where the config says VecNormalize was used (:func:`config_uses_vecnormalize`).

    Raises:
        FileNotFoundError: the config, the model file, the encoder copy or the statistics the config calls for
            are missing.
        ValueError: one of them is truncated, corrupt or does not fit the others; the message names the file.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv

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
    check_model_file(path)
    uses_vn = config_uses_vecnormalize(config, run / CONFIG_FILE)
    vpath = vecnormalize_for(path)
    if uses_vn and not vpath.is_file():
        raise FileNotFoundError(f"{vpath} is missing: {run / CONFIG_FILE} says the policy was trained on "
                                f"VecNormalize-normalised observations (obs_normalization 'vecnormalize'), and "
                                f"{path.name} cannot be run without the statistics saved with it")
    enc_dir = run / ENCODER_DIR
    encoder = config.get("encoder")
    if isinstance(encoder, str) and encoder and not enc_dir.is_dir():
        raise FileNotFoundError(f"{enc_dir} is missing: {run / CONFIG_FILE} names the encoder {encoder!r}, and a "
                                f"run uses its own copy of it (not the folder recorded inside {path.name})")
    custom = None
    if enc_dir.is_dir():  # point the frozen extractor at the run's own copy, wherever the run now is
        from musclewalk.encoders import load_encoder
        from musclewalk.training.config import policy_kwargs

        load_encoder(enc_dir)  # a damaged copy is an error naming its file, before the model is built on it
        custom = {"policy_kwargs": policy_kwargs(config, enc_dir.resolve())}
    model = _load_model(path, custom)
    vn = None
    if uses_vn is False and vpath.is_file():
        logger.warning("%s: ignored, %s says the run used no VecNormalize", vpath, run / CONFIG_FILE)
    elif vpath.is_file():
        dummy = DummyVecEnv([lambda: make_env(config["env_id"], config.get("env_kwargs"),
                                              action_transform=config.get("action_transform", "clip"))])
        try:
            vn = load_vecnormalize(vpath, dummy)
        except BaseException:
            dummy.close()
            raise
        vn.training = False
        vn.norm_reward = False
    return LoadedRun(run, model, config, vn, path)


def _load_model(path: Path, custom: dict[str, Any] | None) -> Any:
    """``PPO.load`` on the CPU; what goes wrong inside SB3 or torch becomes a ValueError naming ``path`` (an
    encoder error, which names its own file, and a missing file pass through)."""
    from stable_baselines3 import PPO

    from musclewalk.encoders.base import EncoderMismatchError

    try:
        return PPO.load(path, device="cpu", custom_objects=custom)
    except (FileNotFoundError, EncoderMismatchError):
        raise
    except Exception as exc:
        raise ValueError(f"{path}: cannot load the PPO model ({type(exc).__name__}: {exc})") from exc
