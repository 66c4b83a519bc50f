"""The run folder of a phase 2 training run: its files, its config read back as typed data, and its policy.

A run folder (``musclewalk act train --out RUN``, written by :mod:`musclewalk.training.train`) holds::

    RUN/config.json         the resolved TrainConfig (musclewalk.training.config), every field: the single
                            record of env id, env kwargs, action transform, encoder, seed and step counts
    RUN/versions.json       package, env id and version, git commit, library versions
    RUN/encoder/            the run's own copy of the frozen encoder artifact (absent for raw observations)
    RUN/model.zip           the final SB3 PPO model
    RUN/vecnormalize.pkl    observation-normalisation statistics, when VecNormalize is used
    RUN/checkpoints/        ppo_<steps>_steps.zip (+ vecnormalize_<steps>_steps.pkl), written atomically
    RUN/best_model.zip      with --eval-freq: the policy that did best on the validation episodes (+
                            vecnormalize_best.pkl); RUN/best_model.json records every validation and the best
    RUN/monitor/            SB3 Monitor CSVs, one per worker and session: <i>.monitor.csv, then
                            resume<S>_<i>.monitor.csv for a session resumed from the checkpoint at step S
    RUN/tb/                 TensorBoard logs (every reward term)

This module is the one reader of that contract (its names are the constants below):

- :func:`read_run_config`: ``RUN/config.json`` as a :class:`RunConfig`, the fields every consumer of a run relies
  on, typed and checked; a missing file, bad JSON, a missing or ill-typed field is an error naming the file and
  the field. The whole record is :attr:`RunConfig.record` (training reads it as its ``TrainConfig``,
  :func:`musclewalk.training.run.read_train_config`).
- The encoder of a run is always its copy ``RUN/encoder`` (:class:`RunEncoder`, with its ``kind`` from the copy's
  ``artifact.json``): paths inside a run are relative to the run and resolved against where it is now, so a run
  can move. The ``encoder`` field of config.json is the artifact the copy was made from, as a path relative to
  the run folder (provenance only; runs before 2026-12-18 recorded it absolute): a
  config naming an encoder whose copy is missing is an error, never a fall-back to the recorded path.
- :func:`load_run`: the policy (:class:`LoadedRun`), every file checked at the boundary (:func:`check_model_file`,
  :func:`load_vecnormalize`): a missing file is a FileNotFoundError, a truncated or mismatched one a ValueError,
  both naming the file and what was expected. A run whose config says it used VecNormalize needs the statistics
  saved with its model file; the frozen encoder extractor is pointed at ``RUN/encoder``.

It sits on the envs floor, below every consumer of a run (data collection, the exoskeleton's wearer, training,
evaluation): a run's policy acts in :func:`musclewalk.envs.make.make_env` of its config, and nothing here needs
more than that (the policy's architecture, the encoder extractor included, comes from the model file itself).
SB3 and torch are imported inside the functions that load a model.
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

from musclewalk.configs import read_json_object
from musclewalk.envs.layout import LayoutMismatchError
from musclewalk.envs.make import check_env_kwargs, make_env

CONFIG_FILE = "config.json"
VERSIONS_FILE = "versions.json"
MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
BEST_MODEL_FILE = "best_model.zip"
BEST_VECNORMALIZE_FILE = "vecnormalize_best.pkl"
BEST_RECORD_FILE = "best_model.json"
ENCODER_DIR = "encoder"
#: The encoder artifact's own record (``musclewalk.encoders.base.ARTIFACT_FILE``), which names its ``kind``.
ENCODER_ARTIFACT_FILE = "artifact.json"
CHECKPOINT_DIR = "checkpoints"
MONITOR_DIR = "monitor"
#: A Monitor CSV's name: ``<i>.monitor.csv`` (worker i of the first session) or ``resume<S>_<i>.monitor.csv``
#: (of the session resumed from the checkpoint at step S, :func:`monitor_session`); group 1 is S, group 2 is i.
MONITOR_FILE = re.compile(r"^(?:resume(\d+)_)?(\d+)\.monitor\.csv$")
TENSORBOARD_DIR = "tb"
#: How the trainer records ``obs_normalization`` (resolved: ``"auto"`` is never written).
OBS_NORMALIZATIONS = ("vecnormalize", "none")
ACTION_TRANSFORMS = ("clip", "tanh")
_CKPT = re.compile(r"ppo_(\d+)_steps\.zip$")
#: The members of a model file written by SB3's ``save`` that loading needs.
_MODEL_MEMBERS = ("data", "policy.pth")
_MODEL_EXPECTED = "a zip with 'data' and 'policy.pth', as PPO.save writes it"
_VECNORMALIZE_EXPECTED = "a pickled stable_baselines3 VecNormalize, as VecNormalize.save writes it"

logger = logging.getLogger(__name__)


# ------------------------------------------------------------------------------------------------- the config


@dataclass(frozen=True)
class RunEncoder:
    """The frozen encoder of a run: its copy ``path`` (``RUN/encoder`` where the run is now) and its ``kind``
    (``"ae"``, ``"vae"``, ``"pca"``: ``kind`` of the copy's artifact.json); ``source`` is the artifact the copy
    was made from, as config.json records it (provenance only, never read)."""

    path: Path
    kind: str
    source: str


@dataclass(frozen=True)
class RunConfig:
    """``RUN/config.json`` as every consumer of a run reads it (:func:`read_run_config`).

    Attributes:
        run_dir: the run folder, where it is now.
        env_id, env_kwargs: the environment the policy was trained in (``gymnasium.make`` arguments).
        action_transform: ``"clip"`` or ``"tanh"`` (:class:`musclewalk.envs.make.ExcitationAction`).
        max_episode_steps: the episode limit of training (control steps).
        obs_normalization: ``"vecnormalize"`` or ``"none"``.
        reward: ``"imitation"``, ``"goal"`` or ``"amp"``.
        encoder: the run's frozen encoder, None for raw observations.
        record: config.json as written (every TrainConfig field).
    """

    run_dir: Path
    env_id: str
    env_kwargs: Mapping[str, Any]
    action_transform: str
    max_episode_steps: int
    obs_normalization: str
    reward: str
    encoder: RunEncoder | None
    record: Mapping[str, Any]

    @property
    def path(self) -> Path:
        """``RUN/config.json``."""
        return self.run_dir / CONFIG_FILE

    @property
    def uses_vecnormalize(self) -> bool:
        """Whether the policy saw VecNormalize-normalised observations."""
        return self.obs_normalization == "vecnormalize"


def read_config(run_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """The run's config.json as it is written (a dict of every TrainConfig field); a missing file, bad JSON or a
    non-object is an error naming it. Typed: :func:`read_run_config`."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a musclewalk run folder: {CONFIG_FILE} is missing")
    return read_json_object(path, "run config")


def _field(record: Mapping[str, Any], path: Path, name: str, ok: Any, expected: str) -> Any:
    if name not in record:
        raise ValueError(f"{path}: field {name!r} is missing (expected {expected}; act train records every "
                         "TrainConfig field)")
    v = record[name]
    if not ok(v):
        raise ValueError(f"{path}: field {name!r} is {v!r}, expected {expected}")
    return v


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def read_run_config(run_dir: str | os.PathLike[str]) -> RunConfig:
    """``RUN/config.json`` as a :class:`RunConfig`, with the run's encoder (:func:`run_encoder`).

    Raises:
        FileNotFoundError: config.json is missing, or it names an encoder and ``RUN/encoder`` is missing.
        ValueError: config.json is not a JSON object, or a field is missing or of the wrong type; the encoder
            copy's artifact.json is unreadable or names no kind. The message names the file and the field.
    """
    run = Path(run_dir)
    record = read_config(run)
    path = run / CONFIG_FILE
    env_id = _field(record, path, "env_id", lambda v: isinstance(v, str) and bool(v), "a gymnasium id")
    env_kwargs = _field(record, path, "env_kwargs", lambda v: isinstance(v, dict) and all(isinstance(k, str)
                                                                                          for k in v),
                        "a JSON object of gymnasium.make arguments")
    transform = _field(record, path, "action_transform", lambda v: v in ACTION_TRANSFORMS,
                       f"one of {list(ACTION_TRANSFORMS)}")
    limit = _field(record, path, "max_episode_steps", lambda v: _is_int(v) and v >= 1, "an integer >= 1")
    obs = _field(record, path, "obs_normalization", lambda v: v in OBS_NORMALIZATIONS,
                 f"one of {list(OBS_NORMALIZATIONS)} (resolved, as act train records it)")
    reward = _field(record, path, "reward", lambda v: isinstance(v, str) and bool(v), "a reward name")
    source = _field(record, path, "encoder", lambda v: v is None or (isinstance(v, str) and bool(v)),
                    "null or the path of the encoder artifact the run's copy was made from")
    check_env_kwargs(env_id, env_kwargs, str(path))  # the env the policy acts in can be built from them
    return RunConfig(run, env_id, dict(env_kwargs), transform, limit, obs, reward, run_encoder(run, source), record)


def run_encoder(run_dir: str | os.PathLike[str], source: str | None) -> RunEncoder | None:
    """The encoder of a run whose config.json records ``source`` as its ``encoder``: None for raw observations,
    else the copy ``RUN/encoder`` with the ``kind`` of its artifact.json.

    Raises:
        FileNotFoundError: ``source`` is set and the copy (or its artifact.json) is missing: a run uses its own
            copy, not the folder it was made from.
        ValueError: the copy's artifact.json is not a JSON object with a string ``kind``.
    """
    run = Path(run_dir)
    enc = run / ENCODER_DIR
    if source is None:
        if enc.exists():
            logger.warning("%s: ignored, %s names no encoder", enc, run / CONFIG_FILE)
        return None
    if not enc.is_dir():
        raise FileNotFoundError(f"{enc} is missing: {run / CONFIG_FILE} names the encoder {source!r}, and a run "
                                "uses its own copy of it (not the folder recorded inside its model file)")
    meta = read_json_object(enc / ENCODER_ARTIFACT_FILE, "encoder artifact record")
    kind = meta.get("kind")
    if not isinstance(kind, str) or not kind:
        raise ValueError(f"{enc / ENCODER_ARTIFACT_FILE}: field 'kind' is {kind!r}, expected an encoder kind")
    return RunEncoder(enc, kind, source)


def config_uses_vecnormalize(config: Mapping[str, Any], source: str | os.PathLike[str] = CONFIG_FILE) -> bool | None:
    """Whether a run's config dict says its observations went through VecNormalize: ``obs_normalization``
    resolved as :class:`~musclewalk.training.config.TrainConfig` does (``"auto"``: VecNormalize without an
    encoder); None where it is not recorded. ``source`` names the config in errors. A run folder's own config:
    :attr:`RunConfig.uses_vecnormalize`."""
    mode = config.get("obs_normalization")
    if mode is None:
        return None
    if mode == "auto":
        return not config.get("encoder")
    if mode not in OBS_NORMALIZATIONS:
        raise ValueError(f"{source}: field 'obs_normalization' is {mode!r}, expected 'vecnormalize' or 'none'")
    return mode == "vecnormalize"


# ---------------------------------------------------------------------------------------------- model files


def monitor_session(start_step: int) -> str:
    """The Monitor file prefix of a training session that starts at ``start_step`` (0: the first; see
    :data:`MONITOR_FILE`)."""
    return f"resume{start_step}_" if start_step else ""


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
    if model_path.name == BEST_MODEL_FILE:
        return model_path.with_name(BEST_VECNORMALIZE_FILE)
    return model_path.with_name(model_path.name.replace("ppo_", "vecnormalize_").replace(".zip", ".pkl"))


def model_file(run_dir: str | os.PathLike[str], checkpoint: str | os.PathLike[str] | None = None) -> Path:
    """The model file a run's policy is loaded from: ``checkpoint`` where given, else ``RUN/model.zip``, else
    (training did not finish) the latest checkpoint. FileNotFoundError where there is none."""
    run = Path(run_dir)
    if checkpoint is not None:
        return Path(checkpoint)
    if (run / MODEL_FILE).is_file():
        return run / MODEL_FILE
    ckpts = checkpoints(run)
    if not ckpts:
        raise FileNotFoundError(f"{run} has neither {MODEL_FILE} nor checkpoints")
    return ckpts[-1][1]


def _read_model_data(path: Path) -> dict[str, Any]:
    """The JSON object of a model file's ``data`` member (checked by :func:`check_model_file`)."""
    with zipfile.ZipFile(path) as z:
        return json.loads(z.read("data").decode("utf-8"))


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
        raise FileNotFoundError(f"model file {p} {'is a folder' if p.is_dir() else 'does not exist'}")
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
        if isinstance(a, np.ndarray) and shape is not None and a.shape != shape:
            raise ValueError(f"{p}: observation statistics 'obs_rms.{name}' have shape {a.shape}, expected {shape} "
                             "(the shape of its observation space)")
        if isinstance(a, np.ndarray) and not np.isfinite(a).all():
            raise ValueError(f"{p}: observation statistics 'obs_rms.{name}' hold {int((~np.isfinite(a)).sum())} "
                             "non-finite values (expected finite running statistics)")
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


# ------------------------------------------------------------------------------------------------ the policy


@dataclass
class LoadedRun:
    """A trained policy with what is needed to run it: ``model`` (SB3 PPO), the run's typed ``config`` and the
    observation normaliser (``obs_rms``-holding VecNormalize or None)."""

    run_dir: Path
    model: Any
    config: RunConfig
    vecnormalize: Any | None
    model_path: Path

    @property
    def env_id(self) -> str:
        return self.config.env_id

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return dict(self.config.env_kwargs)

    @property
    def action_transform(self) -> str:
        return self.config.action_transform

    @property
    def observation_size(self) -> int:
        """Entries of the observations the policy reads."""
        return int(self.model.observation_space.shape[0])

    def make_env(self, env_overrides: dict[str, Any] | None = None, **kw: Any) -> gym.Env:
        """The run's environment (:func:`musclewalk.envs.make.make_env` of its config, with ``env_overrides``
        merged key by key into its env_kwargs; ``kw`` e.g. ``max_episode_steps``, ``render_mode``). An env whose
        observation or action shape is not the policy's (config.json edited since training, or an override that
        changes them) is a ValueError naming the model file and the config."""
        env_kwargs = {**self.env_kwargs, **(env_overrides or {})}
        env = make_env(self.env_id, env_kwargs, action_transform=self.action_transform, **kw)
        for what, ours, theirs in (("observations", self.model.observation_space, env.observation_space),
                                   ("actions", self.model.action_space, env.action_space)):
            if getattr(ours, "shape", None) != getattr(theirs, "shape", None):
                env.close()
                raise ValueError(f"{self.model_path}: the policy saved there takes {what} of shape "
                                 f"{getattr(ours, 'shape', None)}, the env of {self.config.path} "
                                 f"({self.env_id}, its env_kwargs) has {getattr(theirs, 'shape', None)}")
        return env

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the policy saw them in training (VecNormalize statistics, not updated)."""
        return self.vecnormalize.normalize_obs(obs) if self.vecnormalize is not None else obs

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        action, _ = self.model.predict(self.normalize(obs), deterministic=deterministic)
        return action


def load_run(run_dir: str | os.PathLike[str], checkpoint: str | os.PathLike[str] | None = None) -> LoadedRun:
    """Load the final model of ``run_dir`` (or its latest checkpoint if training did not finish, or the given
    ``checkpoint`` file) with its VecNormalize statistics.

    Every file is checked first: ``config.json`` and the encoder copy it calls for (:func:`read_run_config`), the
    model file (:func:`check_model_file`) and the VecNormalize statistics saved with it (:func:`vecnormalize_for`)
    where the config says VecNormalize was used. The encoder copy's artifact is checked when the policy is built
    on it (a damaged file is an error naming it).

    Raises:
        FileNotFoundError: the config, the model file, the encoder copy or the statistics the config calls for
            are missing.
        ValueError: one of them is truncated, corrupt or does not fit the others; the message names the file.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv

    run = Path(run_dir)
    config = read_run_config(run)
    path = model_file(run, checkpoint)
    check_model_file(path)
    vpath = vecnormalize_for(path)
    if config.uses_vecnormalize and not vpath.is_file():
        raise FileNotFoundError(f"{vpath} is missing: {config.path} says the policy was trained on "
                                f"VecNormalize-normalised observations (obs_normalization 'vecnormalize'), and "
                                f"{path.name} cannot be run without the statistics saved with it")
    saved_encoder = _saved_encoder_dir(path)
    if config.encoder is None and saved_encoder is not None:
        raise ValueError(f"{path}: the policy saved there reads a frozen encoder ({saved_encoder}), but "
                         f"{config.path} names none (field 'encoder' is null): a model file of another run?")
    model = _load_model(path, config.encoder)
    vn = None
    if not config.uses_vecnormalize:
        if vpath.is_file():
            logger.warning("%s: ignored, %s says the run used no VecNormalize", vpath, config.path)
    else:
        dummy = DummyVecEnv([lambda: make_env(config.env_id, dict(config.env_kwargs),
                                              action_transform=config.action_transform)])
        try:
            vn = load_vecnormalize(vpath, dummy)
        except BaseException:
            dummy.close()
            raise
        vn.training = False
        vn.norm_reward = False
    return LoadedRun(run, model, config, vn, path)


def _saved_encoder_dir(path: Path) -> str | None:
    """The frozen encoder folder named by the policy kwargs saved in model file ``path`` (checked by
    :func:`check_model_file`; nothing is unpickled), None for a policy on raw observations."""
    stored = _read_model_data(path).get("policy_kwargs")
    fx = stored.get("features_extractor_kwargs") if isinstance(stored, dict) else None
    return str(fx["encoder_dir"]) if isinstance(fx, dict) and "encoder_dir" in fx else None


def _encoder_policy_kwargs(path: Path, encoder: RunEncoder) -> dict[str, Any]:
    """The policy kwargs saved in model file ``path`` with the frozen encoder extractor pointed at the run's copy
    ``encoder.path`` (the saved ones name the folder the run was in when it was trained)."""
    from stable_baselines3.common.save_util import json_to_data

    stored = _read_model_data(path).get("policy_kwargs")
    kwargs = json_to_data(json.dumps({"policy_kwargs": stored})).get("policy_kwargs") if stored else None
    fx = kwargs.get("features_extractor_kwargs") if isinstance(kwargs, dict) else None
    if not isinstance(fx, dict) or "encoder_dir" not in fx:
        config = encoder.path.parent / CONFIG_FILE
        raise ValueError(f"{path}: the policy saved there has no frozen encoder, but {config} names the encoder "
                         f"{encoder.source!r}")
    assert isinstance(kwargs, dict)  # fx is a dict only where kwargs is one
    return {**kwargs, "features_extractor_kwargs": {**fx, "encoder_dir": str(encoder.path.resolve())}}


def _load_model(path: Path, encoder: RunEncoder | None) -> Any:
    """``PPO.load`` on the CPU (its frozen encoder on ``encoder``, the run's copy); what goes wrong inside SB3 or
    torch becomes a ValueError naming ``path`` (an encoder error, which names its own file, and a missing file
    pass through)."""
    from stable_baselines3 import PPO

    custom = None if encoder is None else {"policy_kwargs": _encoder_policy_kwargs(path, encoder)}
    try:
        return PPO.load(path, device="cpu", custom_objects=custom)
    except (FileNotFoundError, LayoutMismatchError):
        raise
    except Exception as exc:
        if encoder is not None and isinstance(exc, ValueError) and str(encoder.path.resolve()) in str(exc):
            raise  # the encoder copy's own check, naming its damaged file
        raise ValueError(f"{path}: cannot load the PPO model ({type(exc).__name__}: {exc})") from exc
