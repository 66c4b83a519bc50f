"""SB3 callbacks of a run: reward terms to TensorBoard, atomic checkpoints, and atomic model saving (through
:mod:`musclewalk.atomic_io`)."""

from __future__ import annotations

import math
import os
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from musclewalk.atomic_io import atomic_write
from musclewalk.envs.run_folder import CHECKPOINT_DIR, checkpoints, vecnormalize_for
from musclewalk.training.vec import REWARD_TERMS, TermMeans


def save_model(model: Any, path: str | os.PathLike[str], extra: Callable[[Path], object] | None = None) -> Path:
    """Save an SB3 model atomically, after its VecNormalize statistics (``vecnormalize_for(path)``, if it trains
    on a VecNormalize) and ``extra(path)`` (a reward plugin's state): a model file present means its companions
    are complete."""
    path = Path(path)
    vn = model.get_vec_normalize_env()
    if vn is not None:
        atomic_write(vecnormalize_for(path), lambda f: pickle.dump(vn, f))
    if extra is not None:
        extra(path)
    return atomic_write(path, model.save)


class RewardTermsCallback(BaseCallback):
    """Logs the mean over each rollout of every reward term in the step infos as ``reward_terms/<term>``."""

    def __init__(self, terms: tuple[str, ...] = REWARD_TERMS, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.terms = terms
        self._stats = TermMeans(terms)

    def _on_rollout_start(self) -> None:
        self._stats.reset()

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            self._stats.add(info)
        return True

    def _on_rollout_end(self) -> None:
        for k, v in self._stats.means().items():
            if not math.isnan(v):
                self.logger.record(f"reward_terms/{k}", v)


class AtomicCheckpointCallback(BaseCallback):
    """Writes ``RUN/checkpoints/ppo_<steps>_steps.zip`` atomically whenever training crosses a multiple of
    ``freq`` env steps -- after ``vecnormalize_<steps>_steps.pkl`` and what ``extra`` writes (e.g. a reward
    plugin's ``amp_<steps>_steps.pt``) -- and keeps the newest ``keep`` (with their companions).

    Checkpoints are taken at the start of a rollout, i.e. right after a PPO update, so a checkpoint holds a
    consistent (parameters, optimiser, step count, normalisation) state and a resumed run repeats nothing; a
    killed run loses at most one interval (rounded up to a rollout of ``n_steps * n_envs`` steps).
    """

    def __init__(self, run_dir: str | os.PathLike[str], freq: int, keep: int = 3,
                 extra: Callable[[Path], object] | None = None, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.extra = extra
        self.dir = Path(run_dir) / CHECKPOINT_DIR
        self.freq = int(freq)
        self.keep = int(keep)
        self._last = 0
        self.saved: list[Path] = []

    def _on_training_start(self) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        self._last = self.num_timesteps

    def _on_rollout_start(self) -> None:
        if self.num_timesteps // self.freq > self._last // self.freq:
            self.save()

    def _on_step(self) -> bool:
        return True

    def save(self) -> Path:
        """Write a checkpoint at the current step count and prune old ones."""
        path = save_model(self.model, self.dir / f"ppo_{self.num_timesteps}_steps.zip", self.extra)
        self._last = self.num_timesteps
        self.saved.append(path)
        if self.verbose:
            print(f"checkpoint {path}")
        for steps, old in checkpoints(self.dir.parent)[:-self.keep]:
            old.unlink(missing_ok=True)  # first: the checkpoint is gone before its companions are
            for companion in self.dir.glob(f"*_{steps}_steps.*"):
                companion.unlink(missing_ok=True)
        return path


class CriticWarmupCallback(BaseCallback):
    """For the first ``steps`` environment steps only the critic learns: the actor (its MLP branch, action head
    and log std) is frozen, so a policy cloned from demonstrations is not moved by the advantages of a critic that
    has not yet seen its own returns. Checked at every rollout start; the actor is released at the first rollout
    past ``steps``."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = int(steps)
        self.frozen: bool | None = None

    def _actor_parameters(self) -> list[Any]:
        from musclewalk.training.demonstrations import actor_parameters

        pol: Any = self.model.policy  # an ActorCriticPolicy (action_net, mlp_extractor)
        params = actor_parameters(pol)
        return params + [pol.log_std] if hasattr(pol, "log_std") else params

    def _set(self, frozen: bool) -> None:
        if frozen is self.frozen:
            return
        for p in self._actor_parameters():
            p.requires_grad_(not frozen)
            if frozen:
                p.grad = None
        self.frozen = frozen
        self.logger.record("train/actor_frozen", float(frozen))

    def _on_rollout_start(self) -> None:
        self._set(self.model.num_timesteps < self.steps)

    def _on_training_end(self) -> None:
        self._set(False)

    def _on_step(self) -> bool:
        return True


class BehaviourCloningCallback(BaseCallback):
    """Behaviour cloning on the run's DAgger aggregate interleaved with PPO (a DAPG-style regulariser, Rajeswaran
    et al. 2018): after each PPO update past ``after_steps`` env steps (the critic's warm-up), ``steps`` Adam
    minibatch steps (``batch_size`` labels each, drawn with ``seed``) of the actor mean's squared error to the
    demonstrator's actions, so PPO's updates cannot carry the policy far from the walker it was cloned from.

    The labels are the run's ``demonstrations.npz`` (raw observations; normalised with the run's current
    VecNormalize statistics where it has them). Only the parameters that set the mean action move
    (:func:`musclewalk.training.demonstrations.actor_parameters`). The Adam moments live in the process: a resumed
    run starts them afresh. Logs ``train/bc_action_mse`` (the mean over the steps of an update)."""

    def __init__(self, demonstrations: str | os.PathLike[str], steps: int, learning_rate: float, batch_size: int,
                 after_steps: int = 0, seed: int = 0) -> None:
        super().__init__()
        self.path = Path(demonstrations)
        self.steps, self.batch_size, self.after_steps = int(steps), int(batch_size), int(after_steps)
        self.learning_rate = float(learning_rate)
        self.seed = int(seed)
        self.updates = 0
        self.last_mse = math.nan

    def _on_training_start(self) -> None:
        import numpy as np
        import torch

        from musclewalk.training.demonstrations import Demonstrations, actor_parameters

        model: Any = self.model  # Box observation and action spaces
        d = Demonstrations.load(self.path, obs_dim=int(model.observation_space.shape[0]),
                                nu=int(model.action_space.shape[0]))
        self._obs, self._actions = d.observations, d.actions
        self._rng = np.random.default_rng(self.seed + self.num_timesteps)  # reproducible per (re)start
        self._opt = torch.optim.Adam(actor_parameters(self.model.policy), lr=self.learning_rate)

    def _on_rollout_start(self) -> None:  # right after the previous PPO update (and before this rollout)
        if self.num_timesteps < self.after_steps or self.num_timesteps == 0:
            return
        self.last_mse = self.fit()
        self.updates += 1
        self.logger.record("train/bc_action_mse", self.last_mse)

    def fit(self) -> float:
        """Take the ``steps`` minibatch steps; returns their mean action MSE."""
        import numpy as np
        import torch

        from musclewalk.training.demonstrations import actor_mse

        vn = self.model.get_vec_normalize_env()
        policy = self.model.policy
        losses = []
        policy.set_training_mode(True)
        for _ in range(self.steps):
            idx = self._rng.integers(0, len(self._obs), size=min(self.batch_size, len(self._obs)))
            obs: Any = self._obs[idx].astype(np.float64)
            if vn is not None:
                obs = vn.normalize_obs(obs)  # a Box space's array
            x = torch.as_tensor(obs, dtype=torch.float32, device=policy.device)
            a = torch.as_tensor(self._actions[idx], dtype=torch.float32, device=policy.device)
            loss = actor_mse(policy, x, a)
            self._opt.zero_grad()
            loss.backward()
            self._opt.step()
            losses.append(loss.item())
        policy.set_training_mode(False)
        return float(np.mean(losses))

    def _on_step(self) -> bool:
        return True
