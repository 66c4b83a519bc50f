"""The one typed configuration of a phase 2 PPO run: the single source of its defaults and of the CLI's help.

Three presets (``--preset``):

- ``"walk"`` (the defaults below, for new users): a standard locomotion PPO recipe. Reference state
  initialisation and the reference phase in the observation (``env_kwargs`` ``init="reference"``,
  ``phase_observation=True``), 16 environments, gamma 0.99 (a 1 s horizon at 0.01 s steps), GAE lambda 0.95,
  learning rate 3e-4, no entropy bonus, 10 epochs of minibatches of 4096, and an initial action std of
  ``exp(-1)`` (``log_std_init``) so that excitations are not saturated by the exploration noise.
- ``"study"``: the study's Table 3.2 (:data:`PRESETS`), kept exactly: seed 42, 20 environments, ``n_steps``
  1024, 4 epochs, minibatch 512, gamma 0.999, GAE lambda 0.9, clip range 0.2, entropy coefficient 0.01, learning
  rate 1e-3, ``log_std_init`` 0, the env's default start and observation (``env_kwargs`` ``{}``).

- ``"exo"`` (``musclewalk exo train``): the walk recipe on ``musclewalk/ExoWalk2D-v0``, where the policy sets an
  exoskeleton's torques for a wearer that walks with its own controller: initial action std ``exp(-1.5)``
  (0.22 of the peak torques, so the exploration noise does not topple the wearer), 2M steps.

All use separate policy and value MLPs of 3 hidden layers of 312 units (tanh). :meth:`TrainConfig.from_preset`
builds a preset; the CLI's precedence is preset < ``--config FILE`` < options, and the JSON fields
(``env_kwargs``, ``reward_kwargs``) are merged key by key across those layers.

How actions reach the muscles (``action_transform``, see :class:`musclewalk.envs.make.ExcitationAction`):

- ``"clip"`` (default): the policy acts in ``Box(-1, 1)``; SB3 clips the Gaussian sample to [-1, 1] and the
  wrapper maps it linearly onto excitations ``u = (a + 1) / 2`` in [0, 1] (saturating at 0 and 1).
- ``"tanh"``: the policy acts in ``Box(-5, 5)`` and the wrapper squashes ``u = (tanh(a) + 1) / 2``.

How observations are normalised (``obs_normalization``):

- ``"auto"`` (default) resolves to ``"vecnormalize"`` for the raw-observation variant (``encoder=None``) and to
  ``"none"`` with an encoder: the frozen encoder z-scores its input with the statistics of its own training
  set (its artifact's normalisation), so it must see raw observations. ``"vecnormalize"`` together with an
  encoder is an error for that reason. With ``phase_observation`` the 2 phase entries (already in [-1, 1]) are
  joined to the encoder's code.
- ``"vecnormalize"``: SB3 ``VecNormalize`` running mean / variance of the observations (clipped at
  ``clip_obs``), saved to ``RUN/vecnormalize.pkl`` and with every checkpoint; rewards are normalised too only
  with ``normalize_reward``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

ACTION_TRANSFORMS = ("clip", "tanh")
OBS_NORMALIZATIONS = ("auto", "vecnormalize", "none")
VEC_ENVS = ("dummy", "subproc")
#: ``"imitation"``: the env's reward as configured (0.6 imitation + 0.4 goal by default); ``"goal"``: the task
#: reward alone (``imitation_weight`` 0, ``goal_weight`` 1 put into ``env_kwargs``); ``"amp"``: a VecEnv
#: wrapper from ``musclewalk.training.amp`` (see :mod:`musclewalk.training.vec`).
REWARDS = ("imitation", "goal", "amp")
ACTIVATIONS = ("tanh", "relu", "elu")
#: Fields holding JSON objects: merged key by key across the preset, a config file and the options.
JSON_FIELDS = ("env_kwargs", "reward_kwargs")

#: The fields each preset sets on top of the dataclass defaults ("walk" is the defaults themselves). "study" is
#: the study's Table 3.2.
PRESETS: dict[str, dict[str, Any]] = {
    "walk": {},
    "study": {"preset": "study", "env_kwargs": {}, "n_envs": 20, "total_timesteps": 10_000_000, "n_steps": 1024,
              "batch_size": 512, "n_epochs": 4, "gamma": 0.999, "gae_lambda": 0.9, "ent_coef": 0.01,
              "learning_rate": 1e-3, "log_std_init": 0.0},
    "exo": {"preset": "exo", "env_id": "musclewalk/ExoWalk2D-v0", "log_std_init": -1.5,
            "total_timesteps": 2_000_000},
}


@dataclass(frozen=True)
class TrainConfig:
    """Configuration of ``musclewalk act train`` (one PPO run). Every field is a ``--field-name`` option."""

    preset: str = field(default="walk", metadata={
        "help": "'walk' (a locomotion recipe: reference starts, phase observation, gamma 0.99, ...), 'study' "
                "(Table 3.2 exactly) or 'exo' (exoskeleton assistance, musclewalk/ExoWalk2D-v0); the other options "
                "override it"})
    # -- environment -------------------------------------------------------------------------------------------
    env_id: str = field(default="musclewalk/Walk3D-v2", metadata={"help": "gymnasium id of the environment"})
    env_kwargs: dict[str, Any] = field(default_factory=lambda: {"init": "reference", "phase_observation": True},
                                       metadata={
        "help": "keyword arguments of gymnasium.make (WalkConfig fields), JSON on the command line, merged into "
                "the preset's, e.g. '{\"target_velocity\": 1.2}'"})
    max_episode_steps: int = field(default=1000, metadata={"help": "episode length limit (control steps)"})
    action_transform: str = field(default="clip", metadata={
        "help": "'clip': actions in [-1, 1] clipped, u = (a + 1) / 2; 'tanh': actions in [-5, 5], "
                "u = (tanh(a) + 1) / 2"})
    reward: str = field(default="imitation", metadata={
        "help": "'imitation' (env reward), 'goal' (imitation_weight 0, goal_weight 1) or 'amp' "
                "(musclewalk.training.amp VecEnv wrapper)"})
    reward_kwargs: dict[str, Any] = field(default_factory=dict, metadata={
        "help": "options of the reward wrapper ('amp'), JSON on the command line"})
    # -- observations ------------------------------------------------------------------------------------------
    encoder: str | None = field(default=None, metadata={
        "help": "frozen phase-1 encoder artifact (copied into RUN/encoder) or none for raw observations"})
    obs_normalization: str = field(default="auto", metadata={
        "help": "'auto' (VecNormalize without an encoder, none with one: the encoder z-scores itself), "
                "'vecnormalize' or 'none'"})
    normalize_reward: bool = field(default=False, metadata={"help": "VecNormalize also scales rewards"})
    clip_obs: float = field(default=10.0, metadata={"help": "VecNormalize clips normalised observations at +-"})
    freeze_obs_stats: bool = field(default=False, metadata={
        "help": "keep the VecNormalize observation statistics fixed during PPO at those the clone was fitted with "
                "(its DAgger aggregate's): a cloned policy is sensitive to its inputs' normalisation drifting as PPO "
                "collects; needs demonstrations and VecNormalize, not with normalize_reward"})
    # -- demonstrations (musclewalk.training.demonstrations) --------------------------------------------------
    demonstrations: str | None = field(default=None, metadata={
        "help": "behaviour cloning before PPO from a demonstrator, 'reflex:PARAMS.json' (a reflex walker of "
                "musclewalk control, e.g. assets/controllers/reflex_2d_1.25_v2.json); none: from scratch"})
    demo_episodes: int = field(default=16, metadata={
        "help": "demonstration episodes (from reference phases spread over the cycle, max_episode_steps each)"})
    dagger_rounds: int = field(default=6, metadata={
        "help": "DAgger rounds after cloning: the policy walks demo_episodes episodes (with its exploration noise), "
                "the demonstrator labels them"})
    bc_epochs: int = field(default=30, metadata={"help": "behaviour-cloning passes over the demonstrations"})
    dagger_epochs: int = field(default=10, metadata={
        "help": "passes over all labels so far after each DAgger round (the policy goes on from its last fit)"})
    bc_learning_rate: float = field(default=1e-3, metadata={"help": "behaviour-cloning Adam learning rate"})
    ppo_bc_steps: int = field(default=0, metadata={
        "help": "behaviour-cloning minibatch steps on the DAgger aggregate after each PPO update past the critic's "
                "warm-up (a DAPG-style regulariser that keeps the actor near its demonstrator; Adam at "
                "bc_learning_rate, batch_size labels a step; needs demonstrations); 0: off"})
    critic_warmup_steps: int = field(default=0, metadata={
        "help": "env steps at the start during which only the critic learns (the actor frozen): a cloned policy "
                "is not moved by an untrained critic's advantages"})
    # -- vectorisation ---------------------------------------------------------------------------------------
    seed: int = field(default=42, metadata={"help": "seed of PPO, the action noise and the environments"})
    n_envs: int = field(default=16, metadata={"help": "parallel environments"})
    vec_env: str = field(default="dummy", metadata={
        "help": "'dummy' (all envs in this process) or 'subproc' (one process per env)"})
    # -- PPO ---------------------------------------------------------------------------------------------------
    total_timesteps: int = field(default=3_000_000, metadata={"help": "environment steps in all"})
    n_steps: int = field(default=1024, metadata={"help": "steps per environment per rollout"})
    batch_size: int = field(default=4096, metadata={"help": "minibatch size"})
    n_epochs: int = field(default=10, metadata={"help": "passes over each rollout"})
    gamma: float = field(default=0.99, metadata={"help": "discount factor"})
    gae_lambda: float = field(default=0.95, metadata={"help": "GAE lambda"})
    clip_range: float = field(default=0.2, metadata={"help": "PPO clip range"})
    ent_coef: float = field(default=0.0, metadata={"help": "entropy coefficient"})
    vf_coef: float = field(default=0.5, metadata={"help": "value-loss coefficient"})
    max_grad_norm: float = field(default=0.5, metadata={"help": "gradient-norm clip"})
    learning_rate: float = field(default=3e-4, metadata={"help": "Adam learning rate (constant)"})
    log_std_init: float = field(default=-1.0, metadata={
        "help": "initial log std of the Gaussian policy (SB3's log_std_init; -1: std 0.37 in action units)"})
    pi_layers: tuple[int, ...] = field(default=(312, 312, 312), metadata={"help": "policy MLP hidden widths"})
    vf_layers: tuple[int, ...] = field(default=(312, 312, 312), metadata={"help": "value MLP hidden widths"})
    activation_fn: str = field(default="tanh", metadata={"help": "MLP activation: 'tanh', 'relu' or 'elu'"})
    device: str = field(default="cpu", metadata={"help": "torch device of the policy"})
    torch_threads: int = field(default=1, metadata={
        "help": "torch intra-op threads (process-wide; 0: torch's default); 1 suits these small MLPs"})
    # -- bookkeeping -------------------------------------------------------------------------------------------
    checkpoint_freq: int = field(default=500_000, metadata={
        "help": "env steps between checkpoints (taken at the first rollout boundary past each multiple)"})
    keep_checkpoints: int = field(default=3, metadata={"help": "checkpoints kept (the newest)"})
    eval_freq: int = field(default=0, metadata={
        "help": "env steps between validations (at the first rollout boundary past each multiple): eval_episodes "
                "deterministic episodes of the current policy; the best is kept as RUN/best_model.zip (most "
                "episodes walking 10 s at 1.2 +- 0.2 m/s, then the lowest mean cumulative RMSE). 0: off"})
    eval_episodes: int = field(default=5, metadata={"help": "episodes per validation"})
    eval_seed: int = field(default=1000, metadata={
        "help": "reset seed of the first validation episode (then +1 each); apart from act evaluate's 0, 1, ..."})
    eval_patience: int = field(default=0, metadata={
        "help": "stop training after this many validations in a row without a new best (0: never stop early)"})
    progress_bar: bool = field(default=True, metadata={"help": "show a progress bar on the console"})

    def __post_init__(self) -> None:
        _check_types(self)
        self._check_choices()
        self._check_counts()
        self._check_coefficients()
        self._check_combinations()

    def _check_choices(self) -> None:
        choices = {"preset": tuple(PRESETS), "action_transform": ACTION_TRANSFORMS,
                   "obs_normalization": OBS_NORMALIZATIONS, "vec_env": VEC_ENVS, "reward": REWARDS,
                   "activation_fn": ACTIVATIONS}
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"TrainConfig.{name} must be one of {list(allowed)}, got {getattr(self, name)!r}")
        if self.demonstrations is not None:
            from musclewalk.training.demonstrations import split_demonstrator

            split_demonstrator(self.demonstrations)  # the form only: the file is checked when the run starts

    def _check_counts(self) -> None:
        for name in ("max_episode_steps", "n_envs", "total_timesteps", "n_steps", "batch_size", "n_epochs",
                     "checkpoint_freq", "keep_checkpoints", "demo_episodes", "bc_epochs", "dagger_epochs"):
            if getattr(self, name) < 1:
                raise ValueError(f"TrainConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.dagger_rounds < 0 or self.critic_warmup_steps < 0 or self.ppo_bc_steps < 0:
            raise ValueError("TrainConfig.dagger_rounds, critic_warmup_steps and ppo_bc_steps must be >= 0, got "
                             f"{self.dagger_rounds}, {self.critic_warmup_steps}, {self.ppo_bc_steps}")
        if self.torch_threads < 0:
            raise ValueError(f"TrainConfig.torch_threads must be >= 0, got {self.torch_threads}")
        for name in ("eval_freq", "eval_patience"):
            if getattr(self, name) < 0:
                raise ValueError(f"TrainConfig.{name} must be >= 0, got {getattr(self, name)}")
        if self.eval_episodes < 1:
            raise ValueError(f"TrainConfig.eval_episodes must be >= 1, got {self.eval_episodes}")
        if self.eval_patience and not self.eval_freq:
            raise ValueError(f"TrainConfig.eval_patience {self.eval_patience} needs eval_freq > 0 (validations to "
                             "count), got eval_freq 0")
        for name in ("pi_layers", "vf_layers"):
            if not getattr(self, name) or min(getattr(self, name)) < 1:
                raise ValueError(f"TrainConfig.{name} needs at least one layer of width >= 1, got "
                                 f"{getattr(self, name)}")

    def _check_coefficients(self) -> None:
        for name in ("gamma", "gae_lambda"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"TrainConfig.{name} must be in [0, 1], got {getattr(self, name)}")
        for name in ("clip_range", "learning_rate", "clip_obs", "bc_learning_rate"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"TrainConfig.{name} must be > 0, got {v}")
        if self.ent_coef < 0 or self.vf_coef < 0 or self.max_grad_norm <= 0:
            raise ValueError("TrainConfig needs ent_coef >= 0, vf_coef >= 0 and max_grad_norm > 0")

    def _check_combinations(self) -> None:
        if self.batch_size > self.n_steps * self.n_envs:
            raise ValueError(f"TrainConfig.batch_size {self.batch_size} exceeds the rollout size "
                             f"n_steps * n_envs = {self.n_steps * self.n_envs}")
        if self.encoder is not None and self.obs_normalization == "vecnormalize":
            raise ValueError("TrainConfig.obs_normalization 'vecnormalize' cannot be used with an encoder: the "
                             "encoder z-scores raw observations with its own statistics (use 'auto' or 'none')")
        if self.freeze_obs_stats and (self.demonstrations is None or self.normalize_reward
                                      or not self.uses_vecnormalize):
            raise ValueError("TrainConfig.freeze_obs_stats needs demonstrations (whose statistics it keeps) and "
                             "VecNormalize observations, without normalize_reward (SB3 freezes the return "
                             f"statistics with them); got demonstrations {self.demonstrations!r}, normalize_reward "
                             f"{self.normalize_reward}, obs_normalization {self.obs_normalization!r}, encoder "
                             f"{self.encoder!r}")
        if self.ppo_bc_steps > 0 and self.demonstrations is None:
            raise ValueError(f"TrainConfig.ppo_bc_steps {self.ppo_bc_steps} needs demonstrations (the DAgger "
                             "aggregate it clones on), got demonstrations None")

    # -- presets -------------------------------------------------------------------------------------------------
    @classmethod
    def from_preset(cls, preset: str = "walk", **overrides: Any) -> TrainConfig:
        """The config of ``preset`` (see :data:`PRESETS`) with ``overrides``; ``env_kwargs`` and ``reward_kwargs``
        given there are merged into the preset's (key by key)."""
        return cls.from_layers(preset, overrides, source="overrides")

    @classmethod
    def from_layers(cls, preset: str, *layers: Mapping[str, Any], source: str = "config") -> TrainConfig:
        """The preset's fields, then each layer's on top (the JSON fields ``env_kwargs`` / ``reward_kwargs``
        merged key by key), validated once at the end (so a layer may be incomplete on its own). A ``preset``
        in a layer only renames the recorded preset."""
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; presets: {sorted(PRESETS)}")
        d = cls.from_dict(PRESETS[preset], source=f"preset {preset!r}").to_dict()
        for layer in layers:
            for k, v in layer.items():
                d[k] = {**d[k], **v} if k in JSON_FIELDS and isinstance(v, Mapping) and k in d else v
        return cls.from_dict(d, source=source)

    # -- derived -------------------------------------------------------------------------------------------------
    @property
    def uses_vecnormalize(self) -> bool:
        """Whether observations go through VecNormalize (``obs_normalization`` resolved)."""
        return self.resolved_obs_normalization == "vecnormalize"

    @property
    def resolved_obs_normalization(self) -> str:
        if self.obs_normalization == "auto":
            return "none" if self.encoder is not None else "vecnormalize"
        return self.obs_normalization

    @property
    def rollout_size(self) -> int:
        return self.n_steps * self.n_envs

    def effective_env_kwargs(self) -> dict[str, Any]:
        """``env_kwargs`` with what ``reward`` implies (``'goal'``: imitation_weight 0, goal_weight 1, unless
        given explicitly)."""
        kw = dict(self.env_kwargs)
        if self.reward == "goal":
            kw.setdefault("imitation_weight", 0.0)
            kw.setdefault("goal_weight", 1.0)
        return kw

    def resolved(self) -> TrainConfig:
        """The config as recorded in ``RUN/config.json``: ``obs_normalization`` made concrete, the reward's env
        kwargs merged into ``env_kwargs`` (so evaluation rebuilds the training env) and the encoder path absolute
        (``RUN/config.json`` then stores it relative to the run, :func:`musclewalk.training.train.recorded_config`).
        Idempotent."""
        enc = None if self.encoder is None else str(Path(self.encoder).expanduser().resolve())
        return dataclasses.replace(self, obs_normalization=self.resolved_obs_normalization,
                                   env_kwargs=self.effective_env_kwargs(), encoder=enc)

    # -- (de)serialisation ---------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        for k, v in d.items():
            if isinstance(v, tuple):
                d[k] = list(v)
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "config") -> TrainConfig:
        """Build from a dict (e.g. ``RUN/config.json``); an unknown or ill-typed field is a ``ValueError`` naming
        the field and ``source`` (:func:`musclewalk.configs.dataclass_from_dict`)."""
        from musclewalk.configs import dataclass_from_dict

        return dataclass_from_dict(cls, data, source)


def load_train_config(path: str | os.PathLike[str]) -> TrainConfig:
    """Read a JSON config file (any subset of the fields); errors name the field and the file."""
    from musclewalk.configs import read_json_object

    return TrainConfig.from_dict(read_json_object(path), source=str(path))


def _check_types(cfg: TrainConfig) -> None:
    """Raise ``TypeError`` naming the first field whose value does not have its annotated type (ints are accepted
    for floats and converted)."""
    hints = typing.get_type_hints(type(cfg))
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        tp = hints[f.name]
        args = typing.get_args(tp)
        optional = type(None) in args
        if optional:
            if v is None:
                continue
            tp = next(a for a in args if a is not type(None))
        origin = typing.get_origin(tp)
        ok: bool
        if tp is float:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool)
            if ok and isinstance(v, int):
                object.__setattr__(cfg, f.name, float(v))
        elif tp is int:
            ok = isinstance(v, int) and not isinstance(v, bool)
        elif tp is bool:
            ok = isinstance(v, bool)
        elif tp is str:
            ok = isinstance(v, str)
        elif origin is tuple:
            ok = isinstance(v, tuple) and all(isinstance(x, int) and not isinstance(x, bool) for x in v)
        elif origin is dict:
            ok = isinstance(v, dict) and all(isinstance(k, str) for k in v)
        else:  # pragma: no cover - a new field of an unhandled type
            ok = True
        if not ok:
            raise TypeError(f"TrainConfig.{f.name} must be {_type_name(hints[f.name])}, got {v!r}")


def _type_name(tp: Any) -> str:
    return str(tp).replace("typing.", "") if not isinstance(tp, type) else tp.__name__


def policy_kwargs(config: TrainConfig | Mapping[str, Any], encoder_dir: str | os.PathLike[str] | None = None
                  ) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` of a run: separate policy and value MLPs (``net_arch=dict(pi=..., vf=...)``) and, with
    ``encoder_dir``, the :class:`~musclewalk.encoders.features.FrozenEncoderExtractor` on that artifact.

    ``config`` may be a (possibly partial) config dict, e.g. ``RUN/config.json``; missing keys take the defaults.
    """
    from torch import nn

    get = (lambda k: getattr(config, k)) if isinstance(config, TrainConfig) else (
        lambda k: config.get(k, _DEFAULTS[k]))
    act = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}[get("activation_fn")]
    kw: dict[str, Any] = {"net_arch": {"pi": [int(x) for x in get("pi_layers")],
                                       "vf": [int(x) for x in get("vf_layers")]},
                          "activation_fn": act, "log_std_init": float(get("log_std_init"))}
    if encoder_dir is not None:
        from musclewalk.encoders.features import frozen_encoder_policy_kwargs

        kw = frozen_encoder_policy_kwargs(str(encoder_dir), passthrough=passthrough_size(
            str(get("env_id")), dict(get("env_kwargs"))), **kw)
    return kw


def passthrough_size(env_id: str, env_kwargs: Mapping[str, Any]) -> int:
    """How many trailing observation entries a frozen encoder leaves unencoded (joined to its code): the phase
    block (:data:`PHASE_SIZE`, with ``phase_observation``), on an exoskeleton task its 3 device blocks (joint
    positions, speeds and torques: 3 entries per driven coordinate), and on a residual task the base
    controller's excitations (:data:`musclewalk.control.residual.BASE_SIZE`, with ``observe_base``)."""
    n = PHASE_SIZE if env_kwargs.get("phase_observation", False) else 0
    import musclewalk.envs as envs

    if env_id in envs.EXO_ENV_IDS:
        from musclewalk.exo.env import ExoConfig
        from musclewalk.model.devices import load_device

        n += 3 * len(load_device(str(env_kwargs.get("device", ExoConfig.device))).joints)
    if env_id in envs.RESIDUAL_ENV_IDS and env_kwargs.get("observe_base", True):
        from musclewalk.control.residual import BASE_SIZE

        n += BASE_SIZE
    return n


#: Size of the env's ``phase`` block (``WalkConfig.phase_observation``): sin and cos.
PHASE_SIZE = 2


_DEFAULTS: dict[str, Any] = {f.name: (f.default if f.default is not dataclasses.MISSING
                                      else cast("Callable[[], Any]", f.default_factory)())
                             for f in dataclasses.fields(TrainConfig)}
