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


def crossed_multiple(last: int, now: int, freq: int) -> bool:
    """Whether the step count went past a multiple of ``freq`` between ``last`` and ``now`` (env steps): when the
    periodic callbacks (checkpoints, validations) act, at the first rollout boundary past each multiple."""
    return now // freq > last // freq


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
        if crossed_multiple(self._last, self.num_timesteps, self.freq):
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


class BestPolicyCallback(BaseCallback):
    """Validation and keep-best (``--eval-freq``): whenever training crosses a multiple of ``freq`` env steps (at
    a rollout start, right after a PPO update, as :class:`AtomicCheckpointCallback`), runs ``episodes``
    deterministic episodes of the current policy on ``make_env()`` from reset seeds ``seed``, ``seed + 1``, ...
    and keeps the best policy so far as ``RUN/best_model.zip`` (with ``vecnormalize_best.pkl``).

    Best: the most episodes walking 10 s at 1.2 +- 0.2 m/s (``walks_10s`` of
    :func:`musclewalk.envs.rollout.episode_metrics`, as ``act evaluate`` counts them), ties broken by the lowest
    mean cumulative RMSE (deg, on the env's clock). Observations are normalised with the run's current
    VecNormalize statistics, not updated. ``RUN/best_model.json`` records every validation and the best, written
    atomically before the model (a resumed run reads it back; were the model file not the recorded best's, the
    record falls back to the validation that matches the file). With ``patience`` > 0 training stops after that
    many validations in a row without a new best (recorded as ``stopped_early``; a resumed run stays stopped).
    Logs ``eval/walking_10s``, ``eval/cumulative_rmse_deg`` and ``eval/mean_speed_m_s``."""

    def __init__(self, run_dir: str | os.PathLike[str], make_env: Callable[[], Any], freq: int, episodes: int = 5,
                 seed: int = 1000, patience: int = 0, verbose: int = 0) -> None:
        super().__init__(verbose)
        from musclewalk.envs.run_folder import BEST_MODEL_FILE, BEST_RECORD_FILE

        self.make_env = make_env
        self.model_path = Path(run_dir) / BEST_MODEL_FILE
        self.record_path = Path(run_dir) / BEST_RECORD_FILE
        self.freq, self.episodes, self.seed, self.patience = int(freq), int(episodes), int(seed), int(patience)
        self.validations: list[dict[str, Any]] = []
        self.best: dict[str, Any] | None = None
        self.stopped_early = False
        self._last = 0
        self._env: Any = None

    @staticmethod
    def score(entry: dict[str, Any]) -> tuple[int, float]:
        """The order of validations: more walking episodes first, then a lower mean cumulative RMSE (NaN last)."""
        rmse = float(entry["cumulative_rmse_deg"])
        return int(entry["walking_10s"]), -rmse if math.isfinite(rmse) else -math.inf

    def _on_training_start(self) -> None:
        from musclewalk.configs import read_json_object
        from musclewalk.envs.run_folder import check_model_file

        self._last = self.num_timesteps
        if self.record_path.is_file():  # a resumed run: the validations so far and the best among them
            rec = read_json_object(self.record_path, "validation record")
            everything = list(rec.get("validations", []))
            # the steps past the checkpoint resumed from are trained again, and validated again
            self.validations = [v for v in everything if v["num_timesteps"] <= self.num_timesteps]
            self.stopped_early = bool(rec.get("stopped_early", False))
            saved = check_model_file(self.model_path) if self.model_path.is_file() else None
            kept = [v for v in everything if v["num_timesteps"] == saved]  # the saved policy stays the one to beat
            self.best = kept[-1] if kept else None
        self._env = self.make_env()

    def _on_training_end(self) -> None:
        if self._env is not None:
            self._env.close()
            self._env = None

    def _on_rollout_start(self) -> None:
        if crossed_multiple(self._last, self.num_timesteps, self.freq):
            self.validate()

    def _on_step(self) -> bool:
        return not self.stopped_early

    def _since_best(self) -> int:
        """Validations after the best one (all of them without a best)."""
        if self.best is None:
            return len(self.validations)
        return sum(v["num_timesteps"] > self.best["num_timesteps"] for v in self.validations)

    def validate(self) -> dict[str, Any]:
        """Run the validation episodes now, record them, and save the policy if it is the best so far."""
        from musclewalk.atomic_io import atomic_write_json
        from musclewalk.envs.rollout import episode_metrics, record_episode, summarise

        self._last = self.num_timesteps
        vn = self.model.get_vec_normalize_env()

        def act(obs: Any) -> Any:
            action, _ = self.model.predict(vn.normalize_obs(obs) if vn is not None else obs, deterministic=True)
            return action

        s = summarise([episode_metrics(record_episode(self._env, act, seed=self.seed + i))
                       for i in range(self.episodes)])
        entry = {"num_timesteps": int(self.num_timesteps), "episodes": self.episodes,
                 "seeds": [self.seed + i for i in range(self.episodes)],
                 **{k: s[k] for k in ("walking_10s", "cumulative_rmse_deg", "mean_speed_m_s",
                                      "mean_episode_duration_s")}}
        self.validations.append(entry)
        improved = self.best is None or self.score(entry) > self.score(self.best)
        if improved:
            self.best = entry
        if self.patience and self._since_best() >= self.patience:
            self.stopped_early = True
        atomic_write_json(self.record_path, {
            "rule": "most episodes walking 10 s at 1.2 +- 0.2 m/s, then the lowest mean cumulative RMSE (deg)",
            "model": self.model_path.name, "best": self.best, "patience": self.patience,
            "stopped_early": self.stopped_early, "validations": self.validations})
        if improved:
            save_model(self.model, self.model_path)
        for k in ("walking_10s", "cumulative_rmse_deg", "mean_speed_m_s"):
            self.logger.record(f"eval/{k}", entry[k])
        if self.verbose:
            print(f"validation at {entry['num_timesteps']}: {entry['walking_10s']}/{self.episodes} walk, "
                  f"RMSE {entry['cumulative_rmse_deg']:.1f} deg{' (best)' if improved else ''}")
        return entry
