"""Adversarial Motion Priors (Peng et al. 2021; Escontrela et al. 2022) as a style reward for SB3 PPO.

The policy is rewarded ``r = w_G * r_goal + w_S * r_style``: ``r_goal`` is the env's goal term (``info["goal"]``,
``exp(-8 (dvx^2 + dvz^2))``), ``r_style`` comes from a discriminator ``D`` that learns to tell reference
transitions ``(phi(s), phi(s'))`` (the reference gait cycle, :func:`reference_transitions`) from the policy's
(:mod:`musclewalk.training.amp_features` defines ``phi``). Pieces:

- :class:`AMPConfig`: every hyper-parameter (dataclass; CLI / config-file ready).
- :class:`Discriminator`: MLP ``2 n_features -> hidden_sizes (ReLU) -> 1`` (default 256-256; the papers use
  1024-512 on GPUs) with a running mean / std input normaliser (buffers, saved with the weights).
- :func:`discriminator_loss` (pure): least-squares GAN, targets +1 reference / -1 policy::

      L = 1/2 (E_ref[(D - 1)^2] + E_pol[(D + 1)^2])                                   (loss="lsgan")
        + w_gp / 2 * E_ref[ ||grad_x D(x)||^2 ]      x: the normalised input (Peng et al. eq. 8, w_gp 10)
        + w_logit * ||W_out||^2                     last-layer weights (logit regularisation, 0.05)
        + w_decay * sum_l ||W_l||^2                 all weight matrices, biases excluded (1e-4)

  ``loss="bce"`` replaces the first line by ``1/2 (BCE(D_ref, 1) + BCE(D_pol, 0))`` on logits.
- :func:`style_reward` (pure): ``max(0, 1 - 0.25 (d - 1)^2)`` (``"lsgan"``) or ``-log(1 - sigmoid(d)) =
  softplus(d)`` (``"bce"``).
- :class:`AMP`: the discriminator, its Adam optimiser, the reference transitions and a FIFO replay buffer of
  recent policy transitions; :meth:`AMP.update` runs ``updates_per_rollout`` minibatch steps; save / load.
- :class:`AMPFeatures` (``gym.Wrapper``, per env): adds ``info["amp_features"]`` = ``phi`` of the state after
  ``reset`` / ``step``, computed from ``env.unwrapped.physics`` before SB3's auto-reset can overwrite it.
- :class:`AMPRewardWrapper` (``VecEnvWrapper``): pairs the stored ``phi(s)`` with ``phi(s')``, scores the
  transitions, stores them in the replay buffer and replaces the reward with the weighted sum (parts in
  ``info["amp_style"]``, ``info["amp_goal"]``, ``info["amp_d"]``; the env's reward in ``info["env_reward"]``).
- :class:`AMPCallback` (``BaseCallback``): discriminator updates on every rollout end (so they interleave with
  PPO updates), ``amp/...`` logging, optional checkpoints of the AMP state next to SB3's.

Wiring (wrapper order)::

    amp = AMP.from_env(make_env(env_id, env_kwargs), AMPConfig())
    venv = DummyVecEnv([lambda: Monitor(AMPFeatures(make_env(env_id, env_kwargs)))] * n_envs)
    venv = AMPRewardWrapper(venv, amp)     # inside VecNormalize: reward normalisation sees the AMP reward
    venv = VecNormalize(venv, ...)
    PPO("MlpPolicy", venv, ...).learn(steps, callback=[AMPCallback(amp), ...])

PPO's advantages then use the combined reward (it is the reward the rollout buffer stores). Monitor (per env,
below the VecEnv) records the env's own reward; a ``VecMonitor`` above :class:`AMPRewardWrapper` would record the
AMP reward.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn
from torch import nn

from musclewalk.atomic_io import atomic_write_bytes
from musclewalk.configs import dataclass_from_dict
from musclewalk.training.amp_features import (
    AMPFeatureMap,
    amp_features,
    amp_features_from_physics,
    feature_names,
    reference_features,
    reference_transitions,
)

__all__ = [
    "AMP", "AMPCallback", "AMPConfig", "AMPFeatureMap", "AMPFeatures", "AMPRewardWrapper", "Discriminator",
    "ReplayBuffer", "amp_checkpoint_for", "amp_features", "amp_features_from_physics", "discriminator_loss",
    "feature_names", "reference_features", "reference_transitions", "style_reward",
]

FloatArray = NDArray[np.float64]
AMP_FILE = "amp.pt"
_LOSSES = ("lsgan", "bce")
_ACTIVATIONS = {"relu": nn.ReLU, "elu": nn.ELU, "tanh": nn.Tanh}
ArrayOrTensor = Any  # a numpy array (or scalar) or a torch tensor


@dataclass(frozen=True)
class AMPConfig:
    """Adversarial-motion-prior settings (defaults: Peng et al. 2021 / Escontrela et al. 2022, sized for CPU)."""

    goal_weight: float = field(default=0.3, metadata={"help": "w_G: weight of the goal term in the reward"})
    style_weight: float = field(default=0.7, metadata={"help": "w_S: weight of the style (discriminator) reward"})
    goal_key: str | None = field(default="goal", metadata={
        "help": "info key of the goal term (the env's raw goal in (0, 1]); none: the env's reward"})
    hidden_sizes: tuple[int, ...] = field(default=(256, 256), metadata={"help": "discriminator hidden widths"})
    activation: str = field(default="relu", metadata={"help": "hidden activation: relu, elu or tanh"})
    loss: str = field(default="lsgan", metadata={"help": "discriminator loss: lsgan (targets +-1) or bce"})
    style_reward: str = field(default="lsgan", metadata={
        "help": "lsgan: max(0, 1 - 0.25 (d - 1)^2); bce: -log(1 - sigmoid(d))"})
    learning_rate: float = field(default=1e-4, metadata={"help": "discriminator Adam learning rate"})
    grad_penalty_weight: float = field(default=10.0, metadata={
        "help": "w_gp: adds w_gp / 2 * E_ref ||dD/dx||^2 (x: normalised input)"})
    logit_reg_weight: float = field(default=0.05, metadata={"help": "weight of ||W_out||^2 (last layer)"})
    weight_decay: float = field(default=1e-4, metadata={"help": "weight of sum ||W||^2 over all weight matrices"})
    updates_per_rollout: int = field(default=20, metadata={"help": "discriminator minibatch steps per PPO rollout"})
    batch_size: int = field(default=256, metadata={"help": "reference and policy samples per minibatch (each)"})
    replay_size: int = field(default=100_000, metadata={"help": "FIFO capacity of policy transitions"})
    normalize_input: bool = field(default=True, metadata={"help": "running mean / std normalisation of phi"})
    norm_eps: float = field(default=1e-6, metadata={"help": "variance floor of the normaliser (std >= sqrt(eps))"})
    reference_samples: int | None = field(default=None, metadata={
        "help": "reference transitions (default 4 per control step of the cycle)"})
    grad_clip: float | None = field(default=None, metadata={"help": "max gradient norm of a step (none: off)"})
    device: str = field(default="cpu", metadata={"help": "torch device of the discriminator"})

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden_sizes", tuple(int(h) for h in self.hidden_sizes))
        if self.loss not in _LOSSES or self.style_reward not in _LOSSES:
            raise ValueError(f"loss and style_reward must be one of {_LOSSES}, "
                             f"got {self.loss!r}, {self.style_reward!r}")
        if self.activation not in _ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(_ACTIVATIONS)}, got {self.activation!r}")
        for f in ("goal_weight", "style_weight", "learning_rate", "grad_penalty_weight", "logit_reg_weight",
                  "weight_decay", "norm_eps"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{f} must be finite and >= 0, got {v!r}")
        for f in ("batch_size", "replay_size"):
            if getattr(self, f) < 1:
                raise ValueError(f"{f} must be >= 1, got {getattr(self, f)!r}")
        if self.updates_per_rollout < 0 or any(h < 1 for h in self.hidden_sizes):
            raise ValueError("updates_per_rollout must be >= 0 and hidden sizes >= 1")

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["hidden_sizes"] = list(self.hidden_sizes)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> AMPConfig:
        """From keyword arguments (``reward_kwargs``, a saved state's config): an unknown field is a TypeError
        naming it, a list for ``hidden_sizes`` a tuple (:func:`musclewalk.configs.dataclass_from_dict`)."""
        return dataclass_from_dict(cls, d, error=TypeError)


# -- discriminator ---------------------------------------------------------------------------------------------
class Discriminator(nn.Module):
    """``D(phi(s), phi(s'))``: an MLP on the normalised transition, one logit per row.

    Args:
        n_features: size of ``phi``; the input is ``2 * n_features`` (``[phi(s), phi(s')]``).
        hidden_sizes: hidden widths (``()``: a linear discriminator).
        activation: ``"relu"``, ``"elu"`` or ``"tanh"``.
        normalize_input: z-score the input with running statistics of ``phi`` (shared by both halves).
        norm_eps: variance floor: ``x_n = (x - mean) / sqrt(var + norm_eps)``.

    Buffers ``obs_mean``, ``obs_var`` (shape ``(n_features,)``, float64) and ``obs_count`` hold the normaliser
    (SB3 ``RunningMeanStd``'s parallel update) and are part of ``state_dict``.
    """

    obs_mean: torch.Tensor
    obs_var: torch.Tensor
    obs_count: torch.Tensor

    def __init__(self, n_features: int, hidden_sizes: tuple[int, ...] = (256, 256), activation: str = "relu",
                 normalize_input: bool = True, norm_eps: float = 1e-6) -> None:
        super().__init__()
        self.n_features = int(n_features)
        self.normalize_input = normalize_input
        self.norm_eps = float(norm_eps)
        layers: list[nn.Module] = []
        width = 2 * self.n_features
        for h in hidden_sizes:
            layers += [nn.Linear(width, h), _ACTIVATIONS[activation]()]
            width = h
        self.trunk = nn.Sequential(*layers)
        self.head = nn.Linear(width, 1)
        self.register_buffer("obs_mean", torch.zeros(self.n_features, dtype=torch.float64))
        self.register_buffer("obs_var", torch.ones(self.n_features, dtype=torch.float64))
        self.register_buffer("obs_count", torch.tensor(1e-4, dtype=torch.float64))

    def weights(self) -> list[torch.Tensor]:
        """All weight matrices (trunk and head), biases excluded."""
        return [m.weight for m in self.modules() if isinstance(m, nn.Linear)]

    @torch.no_grad()
    def update_normalizer(self, phi: torch.Tensor) -> None:
        """Merge a batch of features ``phi`` (shape ``(B, n_features)``) into the running mean / variance."""
        x = phi.detach().to(torch.float64).reshape(-1, self.n_features)
        n = x.shape[0]
        if n == 0 or not self.normalize_input:
            return
        mean, var = x.mean(0), x.var(0, unbiased=False)
        total = self.obs_count + n
        delta = mean - self.obs_mean
        m2 = self.obs_var * self.obs_count + var * n + delta.square() * self.obs_count * n / total
        self.obs_mean += delta * n / total
        self.obs_var.copy_(m2 / total)
        self.obs_count.copy_(total)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        """Transitions ``(B, 2 n_features)`` in feature units -> network input (float32, same shape)."""
        x = x.to(self.head.weight.dtype)
        if not self.normalize_input:
            return x
        mean = self.obs_mean.to(x.dtype).repeat(2)
        std = torch.sqrt(self.obs_var + self.norm_eps).to(x.dtype).repeat(2)
        return (x - mean) / std

    def logits(self, x_normalized: torch.Tensor) -> torch.Tensor:
        """``D`` on normalised input ``(B, 2 n_features)`` -> ``(B,)``."""
        return self.head(self.trunk(x_normalized)).squeeze(-1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``D`` on raw transitions ``(B, 2 n_features)`` -> logits ``(B,)``."""
        return self.logits(self.normalize(x))


def style_reward(d: ArrayOrTensor, kind: str = "lsgan") -> ArrayOrTensor:
    """Style reward of discriminator scores ``d`` (any shape; numpy or torch, same type back).

    ``"lsgan"``: ``max(0, 1 - 0.25 (d - 1)^2)`` in [0, 1] (1 at ``d = 1``, 0 for ``d <= -1`` or ``d >= 3``).
    ``"bce"``: ``-log(1 - sigmoid(d)) = softplus(d)`` in (0, inf).
    """
    if kind not in _LOSSES:
        raise ValueError(f"style reward kind must be one of {_LOSSES}, got {kind!r}")
    if isinstance(d, torch.Tensor):
        if kind == "lsgan":
            return torch.clamp(1.0 - 0.25 * (d - 1.0) ** 2, min=0.0)
        return torch.nn.functional.softplus(d)
    a = np.asarray(d, dtype=np.float64)
    if kind == "lsgan":
        return np.maximum(0.0, 1.0 - 0.25 * (a - 1.0) ** 2)
    return np.logaddexp(0.0, a)



def discriminator_loss(disc: Discriminator, reference: torch.Tensor, policy: torch.Tensor,
                       config: AMPConfig) -> dict[str, torch.Tensor]:
    """The discriminator objective on one minibatch (see the module docstring for the formula).

    Args:
        disc: the discriminator (its normaliser is applied, not updated).
        reference: reference transitions ``(B_ref, 2 n_features)``, feature units.
        policy: policy transitions ``(B_pol, 2 n_features)``.
        config: loss kind and weights (``loss``, ``grad_penalty_weight``, ``logit_reg_weight``, ``weight_decay``).

    Returns:
        ``loss`` (the total, differentiable), ``task_loss`` (LSGAN / BCE term), ``grad_penalty``, ``logit_reg``,
        ``weight_decay`` (weighted terms, they sum to ``loss``), ``d_ref`` and ``d_pol`` (detached logits,
        shapes ``(B_ref,)``, ``(B_pol,)``) and ``grad_norm_sq`` (mean ``||dD/dx||^2`` on reference, unweighted).
    """
    x_ref = disc.normalize(reference).detach().requires_grad_(True)
    d_ref = disc.logits(x_ref)
    d_pol = disc.logits(disc.normalize(policy).detach())
    if config.loss == "lsgan":
        task = 0.5 * ((d_ref - 1.0).square().mean() + (d_pol + 1.0).square().mean())
    else:
        bce = nn.functional.binary_cross_entropy_with_logits
        task = 0.5 * (bce(d_ref, torch.ones_like(d_ref)) + bce(d_pol, torch.zeros_like(d_pol)))
    (grad,) = torch.autograd.grad(d_ref.sum(), x_ref, create_graph=True)
    grad_sq = grad.square().sum(-1).mean()
    gp = 0.5 * config.grad_penalty_weight * grad_sq
    logit = config.logit_reg_weight * disc.head.weight.square().sum()
    decay = config.weight_decay * cast(torch.Tensor, sum(w.square().sum() for w in disc.weights()))  # >= 1 weight
    total = task + gp + logit + decay
    return {"loss": total, "task_loss": task, "grad_penalty": gp, "logit_reg": logit, "weight_decay": decay,
            "d_ref": d_ref.detach(), "d_pol": d_pol.detach(), "grad_norm_sq": grad_sq.detach()}


# -- replay buffer -------------------------------------------------------------------------------------------------
class ReplayBuffer:
    """FIFO ring buffer of the most recent ``capacity`` policy transitions (float32 rows of width ``dim``)."""

    def __init__(self, capacity: int, dim: int) -> None:
        self.capacity, self.dim = int(capacity), int(dim)
        self.data = np.zeros((self.capacity, self.dim), dtype=np.float32)
        self.size = 0
        self.pos = 0  # next row to write
        self.added = 0  # rows added in total

    def __len__(self) -> int:
        return self.size

    def add(self, rows: NDArray[Any]) -> None:
        """Append ``rows`` (shape ``(n, dim)``), overwriting the oldest when full."""
        x = np.asarray(rows, dtype=np.float32).reshape(-1, self.dim)
        if x.shape[0] > self.capacity:
            x = x[-self.capacity:]
        n = x.shape[0]
        end = self.pos + n
        if end <= self.capacity:
            self.data[self.pos:end] = x
        else:
            k = self.capacity - self.pos
            self.data[self.pos:] = x[:k]
            self.data[: n - k] = x[k:]
        self.pos = end % self.capacity
        self.size = min(self.capacity, self.size + n)
        self.added += n

    def sample(self, n: int, rng: np.random.Generator) -> NDArray[np.float32]:
        """``n`` rows drawn uniformly with replacement, shape ``(n, dim)``."""
        if self.size == 0:
            raise ValueError("the replay buffer is empty")
        return self.data[rng.integers(0, self.size, n)]

    def state(self) -> dict[str, Any]:
        """The stored rows, oldest first (for saving)."""
        order = (np.arange(self.size) + (self.pos - self.size)) % self.capacity
        return {"rows": torch.from_numpy(self.data[order].copy()), "added": self.added}


# -- the AMP hub ---------------------------------------------------------------------------------------------------
class AMP:
    """Discriminator, optimiser, reference transitions and replay buffer, shared by :class:`AMPRewardWrapper`
    (scores, stores) and :class:`AMPCallback` (updates, logs).

    Args:
        config: hyper-parameters.
        reference: reference transitions ``(N, 2 n_features)`` (:func:`reference_transitions`).
        feature_names: names of ``phi``'s entries (kept with the saved state; optional).
        seed: seeds the discriminator initialisation and the minibatch sampling (None: nondeterministic).
    """

    def __init__(self, config: AMPConfig, reference: NDArray[Any], feature_names: tuple[str, ...] | None = None,
                 seed: int | None = None) -> None:
        ref = np.asarray(reference, dtype=np.float32)
        if ref.ndim != 2 or ref.shape[1] % 2 or ref.shape[0] < 1:
            raise ValueError(f"reference transitions must have shape (N >= 1, 2 n_features), got {ref.shape}")
        self.config = config
        self.n_features = ref.shape[1] // 2
        self.feature_names = tuple(feature_names) if feature_names is not None else None
        self.device = torch.device(config.device)
        self.reference = torch.from_numpy(ref).to(self.device)
        self.rng = np.random.default_rng(seed)
        with torch.random.fork_rng(devices=[]):
            if seed is not None:
                torch.manual_seed(seed)
            self.disc = Discriminator(self.n_features, config.hidden_sizes, config.activation,
                                      config.normalize_input, config.norm_eps).to(self.device)
        self.disc.update_normalizer(self.reference.reshape(-1, self.n_features))
        self.optimizer = torch.optim.Adam(self.disc.parameters(), lr=config.learning_rate)
        self.replay = ReplayBuffer(config.replay_size, 2 * self.n_features)
        self.n_updates = 0
        self._sums: dict[str, float] = {}
        self._count = 0

    @classmethod
    def from_env(cls, env: gym.Env, config: AMPConfig | None = None, seed: int | None = None) -> AMP:
        """An AMP for a walking env (any wrapping): reference transitions of ``env.unwrapped.reference`` at the
        env's control step ``env.unwrapped.dt`` on its model."""
        cfg = config if config is not None else AMPConfig()
        u = env.unwrapped
        model = u.physics.model  # type: ignore[attr-defined]
        fm = AMPFeatureMap(model)
        ref = reference_transitions(u.reference, float(u.dt), model, cfg.reference_samples,  # type: ignore[attr-defined]
                                    feature_map=fm)
        return cls(cfg, ref, fm.names, seed)

    # -- scoring (env side) -----------------------------------------------------------------------------------
    @torch.no_grad()
    def score(self, transitions: NDArray[Any]) -> tuple[FloatArray, FloatArray]:
        """Discriminator logits and style rewards of transitions ``(B, 2 n_features)`` -> ``(d, style)``, each
        ``(B,)`` float64."""
        x = torch.as_tensor(np.asarray(transitions, dtype=np.float32), device=self.device)
        d = self.disc(x).double().cpu().numpy()
        return d, style_reward(d, self.config.style_reward)

    def add_policy_transitions(self, transitions: NDArray[Any]) -> None:
        """Store policy transitions ``(B, 2 n_features)`` in the replay buffer."""
        self.replay.add(transitions)

    def record(self, **values: NDArray[Any]) -> None:
        """Accumulate per-step values (equal-length arrays) for :meth:`pop_stats` (means since the last pop)."""
        n = 0
        for k, v in values.items():
            a = np.asarray(v, dtype=np.float64)
            self._sums[k] = self._sums.get(k, 0.0) + float(a.sum())
            n = a.size
        self._count += n

    def pop_stats(self) -> dict[str, float]:
        """Means of the :meth:`record` ed values since the last call (``<name>_mean``), then reset."""
        out = {f"{k}_mean": s / self._count for k, s in self._sums.items()} if self._count else {}
        self._sums, self._count = {}, 0
        return out

    # -- training ------------------------------------------------------------------------------------------------
    def update(self, n_steps: int | None = None) -> dict[str, float]:
        """``n_steps`` (default ``updates_per_rollout``) Adam steps on minibatches of ``batch_size`` reference
        and ``batch_size`` replay transitions (uniform, with replacement). The input normaliser is updated with
        each minibatch (both sides) before its loss. Nothing happens while the replay buffer is empty.

        Returns:
            Means over the steps: ``loss``, ``task_loss``, ``grad_penalty``, ``logit_reg``, ``weight_decay``,
            ``d_ref``, ``d_pol`` (mean logits), ``acc_ref`` (fraction d > 0), ``acc_pol`` (fraction d < 0),
            ``style_ref``, ``style_pol`` (style reward of the batches), ``grad_norm_sq``; plus ``replay_size``
            and ``n_updates`` (total steps so far). Empty if no step was taken.
        """
        cfg = self.config
        steps = cfg.updates_per_rollout if n_steps is None else int(n_steps)
        if steps <= 0 or len(self.replay) == 0:
            return {}
        self.disc.train()
        sums: dict[str, float] = {}
        for _ in range(steps):
            ref = self.reference[torch.as_tensor(self.rng.integers(0, len(self.reference), cfg.batch_size),
                                                 device=self.device)]
            pol = torch.as_tensor(self.replay.sample(cfg.batch_size, self.rng), device=self.device)
            self.disc.update_normalizer(torch.cat([ref, pol]).reshape(-1, self.n_features))
            out = discriminator_loss(self.disc, ref, pol, cfg)
            self.optimizer.zero_grad(set_to_none=True)
            out["loss"].backward()
            if cfg.grad_clip is not None:
                nn.utils.clip_grad_norm_(self.disc.parameters(), cfg.grad_clip)
            self.optimizer.step()
            d_ref, d_pol = out["d_ref"], out["d_pol"]
            vals = {k: float(out[k].detach()) for k in ("loss", "task_loss", "grad_penalty", "logit_reg",
                                                         "weight_decay", "grad_norm_sq")}
            vals.update(d_ref=float(d_ref.mean()), d_pol=float(d_pol.mean()),
                        acc_ref=float((d_ref > 0).double().mean()), acc_pol=float((d_pol < 0).double().mean()),
                        style_ref=float(style_reward(d_ref, cfg.style_reward).mean()),
                        style_pol=float(style_reward(d_pol, cfg.style_reward).mean()))
            for k, v in vals.items():
                sums[k] = sums.get(k, 0.0) + v
        self.disc.eval()
        self.n_updates += steps
        stats = {k: v / steps for k, v in sums.items()}
        stats.update(replay_size=float(len(self.replay)), n_updates=float(self.n_updates))
        return stats

    # -- persistence -------------------------------------------------------------------------------------------
    def state_dict(self, include_replay: bool = False) -> dict[str, Any]:
        """Everything needed to resume: config, discriminator (normaliser included), optimiser, reference
        transitions, feature names, update count, optionally the replay buffer. Tensors and plain Python only
        (loadable with ``torch.load(weights_only=True)``)."""
        sd: dict[str, Any] = {
            "format": "musclewalk.amp/1", "config": self.config.to_dict(),
            "feature_names": list(self.feature_names) if self.feature_names is not None else None,
            "discriminator": self.disc.state_dict(), "optimizer": self.optimizer.state_dict(),
            "reference": self.reference.cpu(), "n_updates": self.n_updates,
        }
        if include_replay:
            sd["replay"] = self.replay.state()
        return sd

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` output into this AMP (same feature size and network shape)."""
        if tuple(sd["reference"].shape[1:]) != (2 * self.n_features,):
            raise ValueError(f"saved AMP has {sd['reference'].shape[1] // 2} features, this one {self.n_features}")
        names = sd.get("feature_names")
        if names is not None and self.feature_names is not None and tuple(names) != self.feature_names:
            raise ValueError("saved AMP was made with other features: "
                             f"{names} != {list(self.feature_names)}")
        self.disc.load_state_dict(sd["discriminator"])
        self.optimizer.load_state_dict(sd["optimizer"])
        self.n_updates = int(sd.get("n_updates", 0))
        if "replay" in sd:
            self.replay = ReplayBuffer(self.config.replay_size, 2 * self.n_features)
            self.replay.add(sd["replay"]["rows"].numpy())
            self.replay.added = int(sd["replay"]["added"])

    def save(self, path: str | os.PathLike[str], include_replay: bool = False) -> Path:
        """Write :meth:`state_dict` to ``path`` atomically (``torch.save``)."""
        buf = io.BytesIO()
        torch.save(self.state_dict(include_replay), buf)
        return atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike[str], config: AMPConfig | None = None, seed: int | None = None) -> AMP:
        """An AMP restored from :meth:`save` (its saved config and reference unless ``config`` overrides the
        config: e.g. other reward weights; the network shape must match)."""
        sd = torch.load(path, map_location="cpu", weights_only=True)
        cfg = config if config is not None else AMPConfig.from_dict(sd["config"])
        names = sd.get("feature_names")
        amp = cls(cfg, sd["reference"].numpy(), tuple(names) if names is not None else None, seed)
        amp.load_state_dict(sd)
        return amp


def amp_checkpoint_for(model_path: str | os.PathLike[str]) -> Path:
    """The AMP state saved with a model file: ``model.zip`` -> ``amp.pt``, ``ppo_<n>_steps.zip`` ->
    ``amp_<n>_steps.pt`` (the names :class:`AMPCallback` writes)."""
    p = Path(model_path)
    if p.name.startswith("ppo_") and p.name.endswith("_steps.zip"):
        return p.with_name("amp_" + p.name[len("ppo_"):-len(".zip")] + ".pt")
    return p.with_name(AMP_FILE)


# -- environment side ------------------------------------------------------------------------------------------
class AMPFeatures(gym.Wrapper):
    """Adds ``info["amp_features"]`` (``phi`` of the state after ``reset`` / ``step``, shape ``(n_features,)``,
    float64) and ``info["amp_valid"]`` to a walking env (``env.unwrapped.physics``).

    It must sit inside the VecEnv (wrap each env), because SB3 resets a finished env inside ``step_wait``:
    ``phi`` of a terminal state has to be read from the physics before that reset. A step with
    ``info["sim_unstable"]`` (MuJoCo reset its state) repeats the previous ``phi`` with ``amp_valid=False``.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.physics = env.unwrapped.physics  # type: ignore[attr-defined]
        self.feature_map = AMPFeatureMap(self.physics.model)
        self._last: FloatArray | None = None

    def _phi(self) -> FloatArray:
        return amp_features_from_physics(self.physics, self.feature_map)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._last = self._phi()
        info["amp_features"], info["amp_valid"] = self._last, True
        return obs, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        valid = not info.get("sim_unstable", False)
        if valid or self._last is None:
            self._last = self._phi()
        info["amp_features"], info["amp_valid"] = self._last, valid
        return obs, reward, terminated, truncated, info


class AMPRewardWrapper(VecEnvWrapper):
    """Replaces the reward by ``goal_weight * goal + style_weight * style`` and feeds the replay buffer.

    Per step and env: ``x = [phi(s), phi(s')]`` (``phi(s)`` kept from the previous step or from the reset
    info, ``phi(s')`` from ``info["amp_features"]``), ``d = D(x)``, ``style = style_reward(d)``, ``goal =
    info[config.goal_key]`` (the env's reward if ``goal_key`` is None). Adds to each info ``amp_style``,
    ``amp_goal``, ``amp_d``, ``amp_reward`` (the new reward) and ``env_reward`` (the old one). Transitions with
    ``amp_valid=False`` get ``style = 0`` and are not stored. Needs every env wrapped in :class:`AMPFeatures`
    and a VecEnv keeping ``reset_infos`` (SB3 >= 2.0: DummyVecEnv, SubprocVecEnv).
    """

    def __init__(self, venv: VecEnv, amp: AMP) -> None:
        super().__init__(venv)
        self.amp = amp
        self._phi = np.zeros((self.num_envs, amp.n_features))

    def _reset_features(self, i: int) -> FloatArray:
        infos = getattr(self.venv, "reset_infos", None)
        if infos is None or "amp_features" not in infos[i]:
            raise RuntimeError("no 'amp_features' in the VecEnv's reset_infos: wrap every env in AMPFeatures "
                               "(inside the VecEnv) and use an SB3 >= 2 VecEnv")
        return np.asarray(infos[i]["amp_features"], dtype=np.float64)

    def reset(self) -> Any:
        obs = self.venv.reset()
        for i in range(self.num_envs):
            self._phi[i] = self._reset_features(i)
        return obs

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        try:
            nxt = np.stack([np.asarray(info["amp_features"], dtype=np.float64) for info in infos])
        except KeyError:
            raise RuntimeError("no 'amp_features' in the step info: wrap every env in AMPFeatures") from None
        valid = np.array([bool(info.get("amp_valid", True)) for info in infos])
        x = np.concatenate([self._phi, nxt], axis=1)
        d, style = self.amp.score(x)
        style = np.where(valid, style, 0.0)
        key = self.amp.config.goal_key
        env_reward = np.asarray(rewards, dtype=np.float64)
        goal = env_reward.copy() if key is None else np.array([float(info.get(key, 0.0)) for info in infos])
        cfg = self.amp.config
        reward = cfg.goal_weight * goal + cfg.style_weight * style
        if valid.any():
            self.amp.add_policy_transitions(x[valid])
            self.amp.record(style=style[valid], goal=goal[valid], d_policy=d[valid], reward=reward[valid])
        for i, info in enumerate(infos):
            info["amp_style"], info["amp_goal"], info["amp_d"] = float(style[i]), float(goal[i]), float(d[i])
            info["amp_reward"], info["env_reward"] = float(reward[i]), float(env_reward[i])
            self._phi[i] = self._reset_features(i) if dones[i] else nxt[i]
        return obs, reward.astype(np.float32), dones, infos


# -- SB3 callback ------------------------------------------------------------------------------------------------
class AMPCallback(BaseCallback):
    """Discriminator updates between PPO rollouts, ``amp/...`` logging and AMP checkpoints.

    ``_on_rollout_end`` (SB3 calls it after collecting a rollout, before PPO's update) runs
    :meth:`AMP.update` and records ``amp/<stat>`` for its statistics (``d_ref``, ``d_pol``, ``loss``,
    ``task_loss``, ``grad_penalty``, ``logit_reg``, ``weight_decay``, ``acc_ref``, ``acc_pol``, ``style_ref``,
    ``style_pol``, ``replay_size``, ...) and the rollout's means of the wrapper's values (``style_mean``,
    ``goal_mean``, ``d_policy_mean``, ``reward_mean``). Saturation shows as ``d_ref`` near +1, ``d_pol`` near
    -1 and ``style_mean`` near 0; collapse as both near 0.

    Args:
        amp: the AMP shared with the :class:`AMPRewardWrapper`.
        save_path: write the AMP state here at the end of training (e.g. ``RUN/amp.pt``).
        checkpoint_dir, checkpoint_freq: every ``checkpoint_freq`` calls (as SB3's ``CheckpointCallback``
            counts them) write ``checkpoint_dir/amp_<num_timesteps>_steps.pt`` (matches ``ppo_<n>_steps.zip``).
        include_replay: save the replay buffer too (larger files; without it a resumed run refills it).
    """

    def __init__(self, amp: AMP, save_path: str | os.PathLike[str] | None = None,
                 checkpoint_dir: str | os.PathLike[str] | None = None, checkpoint_freq: int = 0,
                 include_replay: bool = False, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.amp = amp
        self.save_path = Path(save_path) if save_path is not None else None
        self.checkpoint_dir = Path(checkpoint_dir) if checkpoint_dir is not None else None
        self.checkpoint_freq = int(checkpoint_freq)
        self.include_replay = include_replay
        self.last_stats: dict[str, float] = {}

    def _on_step(self) -> bool:
        if self.checkpoint_dir is not None and self.checkpoint_freq > 0 and self.n_calls % self.checkpoint_freq == 0:
            self.amp.save(self.checkpoint_dir / f"amp_{self.num_timesteps}_steps.pt", self.include_replay)
        return True

    def _on_rollout_end(self) -> None:
        stats = {**self.amp.pop_stats(), **self.amp.update()}
        for k, v in stats.items():
            self.logger.record(f"amp/{k}", v)
        self.last_stats = stats

    def _on_training_end(self) -> None:
        if self.save_path is not None:
            self.amp.save(self.save_path, self.include_replay)
