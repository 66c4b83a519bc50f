"""Demonstrations for phase 2: the reflex walker's episodes, and behaviour cloning of a PPO policy on them.

A PPO run with ``demonstrations="reflex:PARAMS.json"`` (``act train --demonstrations ...``) first rolls out that
reflex controller (:mod:`musclewalk.control`) in the run's own environment (its observation, phase block
included, and its action mapping), then fits the fresh policy to it before PPO starts:

- the actor's mean action to the demonstrated action, mean squared error in the policy's action space (the
  log std is left as initialised, so PPO still explores);
- the critic to the demonstrations' discounted returns (Monte Carlo, ``gamma`` of the run), so the first PPO
  updates do not follow the advantages of an untrained value function;
- with VecNormalize, its observation statistics are first set from the demonstrations.

Then ``dagger_rounds`` rounds of DAgger (Ross et al. 2011): the cloned policy walks, the controller labels the
states it visits, and the policy is fitted again on all the labels so far, which removes most of plain cloning's
compounding error. The learner acts with its exploration noise (the policy's initial std) during these rounds,
so the labels also cover the perturbed states PPO's sampling will visit (as DART, Laskey et al. 2017). The
aggregate is saved to ``RUN/demonstrations.npz`` after every round, and the fitted learner with it to
``RUN/dagger_policy.pt`` (:func:`save_learner`: its weights, the torch random state its exploration noise draws
from, the rounds' figures). A run killed during DAgger restarts from the last round whose fit was saved, with those
weights, and goes on exactly as it would have (:func:`restore_learner`); an aggregate without a saved learner (a run
of an older version, or an aggregate copied into a new run) is fitted afresh. The cloning's figures are written to
``RUN/bc.json``.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
import time
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from musclewalk.atomic_io import atomic_path

if TYPE_CHECKING:
    from stable_baselines3.common.running_mean_std import RunningMeanStd

DEMO_FILE = "demonstrations.npz"
LEARNER_FILE = "dagger_policy.pt"
BC_FILE = "bc.json"
#: The demonstrators ``TrainConfig.demonstrations`` may name, as ``KIND:PATH``.
DEMONSTRATORS = ("reflex",)


@dataclass(frozen=True)
class Demonstrations:
    """Recorded episodes of a demonstrator, flattened over steps (``N`` steps in all).

    Attributes:
        observations: ``(N, obs_dim)`` float32, the env's observations (raw units) the actions answered.
        actions: ``(N, nu)`` float32, the actions in the policy's action space (the inverse of the run's
            ``action_transform``).
        returns: ``(N,)`` float32, discounted returns-to-go of the env reward within each episode.
        episode_lengths: ``(E,)`` int64, steps per episode (they sum to ``N``).
        speeds: ``(E,)`` float64, mean forward pelvis speed of each episode (m/s).
        rounds: ``(E,)`` int64, the round that collected each episode (0: the demonstrator acting, k >= 1: DAgger
            round k, the learner acting).
    """

    observations: NDArray[np.float32]
    actions: NDArray[np.float32]
    returns: NDArray[np.float32]
    episode_lengths: NDArray[np.int64]
    speeds: NDArray[np.float64]
    rounds: NDArray[np.int64]

    def __post_init__(self) -> None:
        n = int(np.sum(self.episode_lengths))
        shapes = {"observations": self.observations.shape[0], "actions": self.actions.shape[0],
                  "returns": self.returns.shape[0]}
        bad = {k: v for k, v in shapes.items() if v != n}
        per_episode = self.speeds.shape == self.rounds.shape == self.episode_lengths.shape
        if bad or not per_episode:
            raise ValueError(f"demonstrations: episode_lengths sum to {n} steps but "
                             f"{bad or 'speeds / rounds'} disagree")

    @property
    def last_round(self) -> int:
        """The last round collected (0: the demonstrator's episodes only)."""
        return int(self.rounds.max()) if self.rounds.size else -1

    @property
    def n_steps(self) -> int:
        return int(self.observations.shape[0])

    def up_to_round(self, last: int) -> Demonstrations:
        """The episodes of rounds ``0..last`` (they come first: rounds are appended in order)."""
        keep = self.rounds <= last
        if not np.all(keep[:int(keep.sum())]):
            raise ValueError(f"demonstrations: rounds are not in order ({self.rounds.tolist()})")
        n = int(self.episode_lengths[keep].sum())
        return Demonstrations(self.observations[:n], self.actions[:n], self.returns[:n],
                              self.episode_lengths[keep], self.speeds[keep], self.rounds[keep])

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write an ``.npz`` atomically (temp file, then rename)."""
        out = Path(path)
        with atomic_path(out, ".npz") as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, **{name: getattr(self, name) for name in _FIELDS})
        return out

    @classmethod
    def load(cls, path: str | os.PathLike[str], obs_dim: int | None = None, nu: int | None = None
             ) -> Demonstrations:
        """Read a :meth:`save` file; a missing array, a truncated file or other sizes than ``obs_dim`` / ``nu``
        are a ``ValueError`` naming the file."""
        p = Path(path)
        try:
            with np.load(p) as z:
                arrays = {name: z[name] for name in _FIELDS}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise ValueError(f"{p}: not a demonstrations file ({exc})") from exc
        d = cls(**arrays)
        if obs_dim is not None and d.observations.shape[1] != obs_dim:
            raise ValueError(f"{p}: observations have {d.observations.shape[1]} entries, the env has {obs_dim}")
        if nu is not None and d.actions.shape[1] != nu:
            raise ValueError(f"{p}: actions have {d.actions.shape[1]} entries, the env has {nu}")
        return d


#: The arrays of a :class:`Demonstrations`, in field order (the ``.npz`` keys).
_FIELDS = tuple(f.name for f in dataclasses.fields(Demonstrations))


def split_demonstrator(spec: str) -> tuple[str, str]:
    """``"reflex:PATH"`` -> ``("reflex", "PATH")``; another form is a ``ValueError`` naming the accepted one."""
    from musclewalk.control.policy import split_policy_spec

    return split_policy_spec(spec, tuple(DEMONSTRATORS), "demonstrations", "PATH",
                             "reflex:assets/controllers/reflex_2d_1.25_v2.json")


def parse_demonstrator(spec: str) -> tuple[str, Path]:
    """:func:`split_demonstrator`, and the parameter file must exist (``FileNotFoundError`` otherwise)."""
    kind, path = split_demonstrator(spec)
    if not Path(path).is_file():
        raise FileNotFoundError(f"demonstrations {spec!r}: no such parameter file {path}")
    return kind, Path(path)


def inverse_action(excitation: NDArray[np.floating], transform: str, bound: float = 5.0) -> NDArray[np.float32]:
    """The policy action that :class:`~musclewalk.envs.make.ExcitationAction` maps onto ``excitation`` (in
    [0, 1], shape ``(..., nu)``): ``2 u - 1`` for ``"clip"``, ``artanh(2 u - 1)`` (within +-``bound``) for
    ``"tanh"``."""
    x = np.clip(2.0 * np.asarray(excitation, dtype=np.float64) - 1.0, -1.0, 1.0)
    if transform == "clip":
        return x.astype(np.float32)
    if transform == "tanh":
        lim = float(np.tanh(bound))
        return np.arctanh(np.clip(x, -lim, lim)).astype(np.float32)
    raise ValueError(f"action transform must be 'clip' or 'tanh', got {transform!r}")


def discounted_returns(rewards: NDArray[np.floating], gamma: float) -> NDArray[np.float64]:
    """Returns-to-go ``G_t = r_t + gamma G_{t+1}`` of one episode (shape ``(T,)``; ``G`` after the end is 0)."""
    r = np.asarray(rewards, dtype=np.float64)
    g = np.zeros_like(r)
    acc = 0.0
    for t in range(len(r) - 1, -1, -1):
        acc = r[t] + gamma * acc
        g[t] = acc
    return g


def collect_reflex(params: str | os.PathLike[str], env_id: str, env_kwargs: dict[str, Any], *,
                   action_transform: str, episodes: int, max_steps: int, gamma: float, seed: int = 0,
                   learner: Callable[[NDArray[np.float32]], NDArray[np.float32]] | None = None,
                   round_index: int = 0) -> Demonstrations:
    """Roll out the reflex controller of ``params`` in ``env_id`` with the run's ``env_kwargs`` (over the
    parameter file's own, e.g. its ``init_activation``), from ``episodes`` reference phases spread evenly over
    the cycle (or, when ``env_kwargs`` fix ``init_phase``, from that phase with reset seeds ``seed + e``: perturbed
    starts where the env has a ``reset_noise_scale``), each for up to ``max_steps`` control steps.

    With ``learner`` (observation -> action in the policy's action space) the learner acts and the controller,
    fed the same observations, only labels them: the states a cloned policy visits, with the expert's answers
    (DAgger, Ross et al. 2011). The controller keeps its own state machine along the learner's trajectory.
    ``round_index`` is recorded as each episode's round."""
    from musclewalk.control.params import ReflexParams
    from musclewalk.control.reflex import ReflexController
    from musclewalk.envs.make import make_env

    if episodes < 1 or max_steps < 1:
        raise ValueError(f"need episodes >= 1 and max_steps >= 1, got {episodes}, {max_steps}")
    p = ReflexParams.load(params)
    kw = {"init": "reference", **p.env_kwargs, **env_kwargs}
    controller = ReflexController(p, env_id, kw)
    env = make_env(env_id, kw, max_episode_steps=max_steps, action_transform=action_transform)
    obs_l: list[NDArray[np.float32]] = []
    act_l: list[NDArray[np.float32]] = []
    ret_l: list[NDArray[np.float64]] = []
    lengths, speeds = [], []
    try:
        u: Any = env.unwrapped  # the walking env behind the wrappers
        vx = u.observation_layout.index("joint_vel", "pelvis_tx")
        fixed = kw.get("init_phase") is not None  # the env's own start phase, perturbed per seed
        for e in range(episodes):
            obs, _ = env.reset(seed=seed + e, options=None if fixed else {"phase": e / episodes})
            controller.reset(env, np.random.default_rng(seed + e))
            rewards, v = [], []
            done = False
            while not done:
                label = inverse_action(controller.act(obs), action_transform)
                obs_l.append(np.asarray(obs, dtype=np.float32))
                act_l.append(label)
                obs, r, term, trunc, _ = env.step(label if learner is None else learner(obs))
                rewards.append(float(r))
                v.append(float(obs[vx]))
                done = term or trunc
            ret_l.append(discounted_returns(np.asarray(rewards), gamma))
            lengths.append(len(rewards))
            speeds.append(float(np.mean(v)))
    finally:
        env.close()
    return Demonstrations(np.stack(obs_l), np.stack(act_l), np.concatenate(ret_l).astype(np.float32),
                          np.asarray(lengths, dtype=np.int64), np.asarray(speeds, dtype=np.float64),
                          np.full(len(lengths), round_index, dtype=np.int64))


def concatenate(parts: Sequence[Demonstrations]) -> Demonstrations:
    """The episodes of ``parts``, in order, as one :class:`Demonstrations`."""
    return Demonstrations(**{name: np.concatenate([getattr(d, name) for d in parts]) for name in _FIELDS})


def policy_actor(model: Any, deterministic: bool = True) -> Callable[[NDArray[np.float32]], NDArray[np.float32]]:
    """Raw observation -> ``model``'s action (normalised first where the run uses VecNormalize); with
    ``deterministic=False`` a sample with the policy's exploration noise."""
    from stable_baselines3.common.vec_env import VecNormalize

    venv = model.get_env()
    norm = venv.normalize_obs if isinstance(venv, VecNormalize) else (lambda o: o)

    def act(obs: NDArray[np.float32]) -> NDArray[np.float32]:
        x = cast("NDArray[np.float64]", norm(np.asarray(obs, dtype=np.float64)[None]))  # a Box space's array
        a, _ = model.predict(x.astype(np.float32), deterministic=deterministic)
        return np.asarray(a[0], dtype=np.float32)

    return act


def normalise_to(model: Any, demos: Demonstrations) -> NDArray[np.float64]:
    """Set ``model``'s VecNormalize observation statistics (if its env has them) from ``demos`` and return the
    demonstrations' observations ``(N, obs_dim)`` as the policy sees them (normalised, or raw without
    VecNormalize)."""
    from stable_baselines3.common.vec_env import VecNormalize

    venv = model.get_env()
    obs = demos.observations.astype(np.float64)
    if isinstance(venv, VecNormalize):
        rms = cast("RunningMeanStd", venv.obs_rms)  # a Box observation space: one RunningMeanStd
        rms.mean = obs.mean(axis=0)
        rms.var = obs.var(axis=0)
        rms.count = float(len(obs))
        obs = cast("NDArray[np.float64]", venv.normalize_obs(obs))
    return obs


def actor_mse(policy: Any, obs: Any, actions: Any) -> Any:
    """Mean squared error (a scalar tensor) of an SB3 ActorCriticPolicy's mean action at ``obs`` ``(B, obs_dim)``
    (as the policy sees them) against ``actions`` ``(B, nu)`` (the policy's action space)."""
    import torch

    return torch.mean((policy.get_distribution(obs).distribution.mean - actions) ** 2)


def actor_parameters(policy: Any) -> list[Any]:
    """The parameters of an SB3 ActorCriticPolicy's actor that set its mean action: its MLP branch and action
    head (not the log std, the features extractor or the value branch)."""
    return list(policy.action_net.parameters()) + list(policy.mlp_extractor.policy_net.parameters())


def behaviour_clone(model: Any, demos: Demonstrations, *, epochs: int, learning_rate: float, batch_size: int,
                    seed: int = 0) -> dict[str, Any]:
    """Fit ``model``'s (an SB3 PPO) actor mean to ``demos.actions`` and its critic to ``demos.returns`` by
    minibatch Adam over ``epochs`` passes; with a VecNormalize env its observation statistics are set from the
    demonstrations first. The policy's log std is not trained. Returns the figures written to ``bc.json``."""
    import torch

    t0 = time.perf_counter()
    obs = normalise_to(model, demos)
    policy = model.policy
    device = policy.device
    x = torch.as_tensor(obs, dtype=torch.float32, device=device)
    a = torch.as_tensor(demos.actions, dtype=torch.float32, device=device)
    g = torch.as_tensor(demos.returns, dtype=torch.float32, device=device)
    params = [p for n, p in policy.named_parameters() if p.requires_grad and n != "log_std"]
    opt = torch.optim.Adam(params, lr=learning_rate)
    rng = np.random.default_rng(seed)
    n = len(x)
    history: list[tuple[float, float]] = []
    policy.set_training_mode(True)
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(n), device=device)
        sums = [0.0, 0.0]
        for start in range(0, n, batch_size):
            idx = order[start:start + batch_size]
            pi_loss = actor_mse(policy, x[idx], a[idx])
            v_loss = torch.mean((policy.predict_values(x[idx]).squeeze(-1) - g[idx]) ** 2)
            loss = pi_loss + 0.5 * v_loss / max(float(g.var()), 1e-8)  # the critic's loss on the returns' scale
            opt.zero_grad()
            loss.backward()
            opt.step()
            sums[0] += pi_loss.item() * len(idx)
            sums[1] += v_loss.item() * len(idx)
        history.append((sums[0] / n, sums[1] / n))
    policy.set_training_mode(False)
    return {"samples": n, "episodes": int(len(demos.episode_lengths)),
            "demo_mean_episode_steps": float(np.mean(demos.episode_lengths)),
            "demo_mean_speed_m_s": float(np.mean(demos.speeds)), "epochs": epochs,
            "action_mse_first": history[0][0], "action_mse_last": history[-1][0],
            "value_mse_first": history[0][1], "value_mse_last": history[-1][1],
            "return_var": float(g.var()), "wall_s": round(time.perf_counter() - t0, 2)}


def save_learner(model: Any, path: str | os.PathLike[str], demos: Demonstrations,
                 rounds: list[dict[str, Any]]) -> Path:
    """Write the DAgger learner fitted on ``demos`` (atomically): ``model``'s policy weights, the torch random
    state (the learner's exploration noise of the next round draws from it), the aggregate's last round and size
    it was fitted on, and the figures of the ``rounds`` so far."""
    import torch

    out = Path(path)
    state = {"round": demos.last_round, "samples": demos.n_steps, "policy": model.policy.state_dict(),
             "torch_rng": torch.get_rng_state(), "rounds": rounds}
    with atomic_path(out, ".pt") as tmp:
        torch.save(state, tmp)
    return out


def restore_learner(model: Any, path: str | os.PathLike[str], demos: Demonstrations
                    ) -> tuple[Demonstrations, list[dict[str, Any]]] | None:
    """Put the learner of a :func:`save_learner` file back into ``model`` (weights, torch random state and the
    VecNormalize statistics of its aggregate) for a restart during DAgger.

    ``demos`` is the run's saved aggregate. If the run was killed after a round's collection was saved but before
    its fit was, that round is dropped (it is collected again, from the same random state, so the restart
    repeats it exactly). Returns the aggregate the learner was fitted on and the rounds' figures, or None if there
    is no file or it does not belong to ``demos`` (other rounds or sizes: the aggregate is then fitted afresh).
    A file that cannot be read is a ``ValueError`` naming it."""
    import torch

    p = Path(path)
    if not p.is_file():
        return None
    try:
        state = torch.load(p, map_location=model.policy.device, weights_only=True)
        fitted_round, samples = int(state["round"]), int(state["samples"])
    except (OSError, RuntimeError, KeyError, EOFError, ValueError, pickle.UnpicklingError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{p}: not a DAgger learner file ({exc}); delete it to fit the aggregate afresh") from exc
    if not 0 <= fitted_round <= demos.last_round:
        return None
    fitted = demos.up_to_round(fitted_round)
    if fitted.n_steps != samples:
        return None
    try:
        model.policy.load_state_dict(state["policy"])
    except (RuntimeError, KeyError) as exc:
        raise ValueError(f"{p}: the saved learner does not fit this run's policy ({exc}); delete it to fit the "
                         "aggregate afresh") from exc
    torch.set_rng_state(state["torch_rng"])
    normalise_to(model, fitted)
    return fitted, list(state["rounds"])
