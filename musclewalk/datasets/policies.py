"""Behaviour policies for collecting observation datasets (``musclewalk see collect --policy ...``).

Every policy has the same small interface (:class:`Policy`): ``make_env(max_episode_steps)`` builds the
environment it acts in, ``reset(env, rng)`` starts an episode, ``act(obs)`` returns the action for one control
step, ``describe()`` is its JSON-ready provenance. Three kinds:

- ``random`` (:class:`SmoothedRandomExcitation`): low-pass-filtered uniform excitations, per muscle
  ``u[k+1] = u[k] + alpha (w[k] - u[k])``, ``w[k] ~ U(low, high)`` i.i.d., ``alpha = 1 - exp(-dt / tau)``
  (a first-order filter with time constant ``tau`` s, ``dt`` the env's control step). ``u`` is a convex
  combination of values in ``[low, high]``, so it never leaves that range; ``u[0] ~ U(low, high)``. Stationary
  mean ``(low + high) / 2``, std ``(high - low) / sqrt(12) * sqrt(alpha / (2 - alpha))``, autocorrelation
  ``(1 - alpha) ** lag``.
- ``reference`` (:class:`ReferencePD`): excitations from a joint-space PD law tracking the env's reference
  motion (see its docstring for the law).
- ``sb3:RUN_DIR`` (:class:`SB3Policy`): a saved stable-baselines3 policy, run in the environment of its run
  (:func:`musclewalk.envs.run_folder.load_run`).
- ``reflex:PARAMS.json`` (:func:`reflex_policy`): the spinal-reflex controller of :mod:`musclewalk.control.reflex`
  with a parameter file, in the env the file names.

:class:`Policy` itself lives in :mod:`musclewalk.control.policy` (re-exported here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.control.policy import Obs, Policy

__all__ = ["Policy", "ReferencePD", "SB3Policy", "SmoothedRandomExcitation", "reflex_policy", "smoothing_coefficient"]

FloatArray = NDArray[np.float64]

#: A muscle "spans" a coordinate when its moment arm about it exceeds this (m; smaller values are round-off).
MIN_MOMENT_ARM = 1e-6


def _walk_env(env_id: str, env_kwargs: dict[str, Any], max_episode_steps: int) -> gym.Env:
    import musclewalk.envs  # noqa: F401  (registers the ids)

    return gym.make(env_id, max_episode_steps=max_episode_steps, **env_kwargs)


def smoothing_coefficient(dt: float, tau: float) -> float:
    """``alpha = 1 - exp(-dt / tau)`` of a first-order low-pass filter (``tau`` <= 0: no smoothing, 1.0)."""
    return 1.0 if tau <= 0 else 1.0 - math.exp(-dt / tau)


@dataclass
class SmoothedRandomExcitation:
    """Low-pass-filtered uniform random excitations in ``[low, high]`` (module docstring gives the process).

    Args:
        env_id: registered env id.
        env_kwargs: keyword arguments of ``gymnasium.make`` (``init``, ``reset_noise_scale``, ...).
        tau: filter time constant (s); 0 gives white uniform noise.
        low, high: excitation range, ``0 <= low <= high <= 1``.
    """

    env_id: str
    env_kwargs: dict[str, Any]
    tau: float = 0.1
    low: float = 0.0
    high: float = 1.0
    name: str = "random"

    def __post_init__(self) -> None:
        if not 0.0 <= self.low <= self.high <= 1.0:
            raise ValueError(f"random excitations need 0 <= low <= high <= 1, got low={self.low}, high={self.high}")
        if not (math.isfinite(self.tau) and self.tau >= 0):
            raise ValueError(f"random_tau must be finite and >= 0 s, got {self.tau}")
        self._u = np.zeros(0)
        self._alpha = 1.0
        self._rng = np.random.default_rng(0)

    def make_env(self, max_episode_steps: int) -> gym.Env:
        return _walk_env(self.env_id, self.env_kwargs, max_episode_steps)

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        n = int(env.action_space.shape[0])  # type: ignore[index]
        self._alpha = smoothing_coefficient(float(env.unwrapped.dt), self.tau)  # type: ignore[attr-defined]
        self._rng = rng
        self._u = rng.uniform(self.low, self.high, n)

    def act(self, obs: Obs) -> NDArray[np.float32]:
        out = self._u.astype(np.float32)
        w = self._rng.uniform(self.low, self.high, self._u.shape)
        self._u += self._alpha * (w - self._u)
        return out

    def describe(self) -> dict[str, Any]:
        return {"kind": self.name, "process": "u[k+1] = u[k] + alpha (w[k] - u[k]), w ~ U(low, high)",
                "tau_s": self.tau, "low": self.low, "high": self.high}


def dense_actuator_moment(model: mujoco.MjModel, data: mujoco.MjData) -> FloatArray:
    """MuJoCo's actuator moment matrix ``d actuator_length / d qpos`` densified, shape ``(nu, nv)`` (m or 1)."""
    M = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(M, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind)
    return M


@dataclass
class ReferencePD:
    """Excitations from a PD law on the joint coordinates, tracking the env's reference motion.

    Law, at every control step (``q``, ``qd``: the observation's ``joint_pos`` / ``joint_vel`` of the controlled
    coordinates; ``q_ref``, ``qd_ref``: ``env.reference_state()`` at the current step):

    1. desired joint torques ``tau = kp (q_ref - q) + kd (qd_ref - qd)`` (N m), shape ``(c,)``;
    2. muscle torque map ``A = -R * F_max[:, None]`` (shape ``(22, c)``, N m per unit excitation), ``R`` the
       moment-arm rows of ``data.actuator_moment`` for the coordinates' dofs (muscles pull: MuJoCo muscle forces
       are negative, so excitation ``u`` gives roughly ``A.T @ u``, ignoring force-length-velocity and
       activation dynamics);
    3. ridge-regularised least squares towards a baseline ``u0``:
       ``u = argmin |A.T u - tau|^2 + ridge |u - u0|^2 = (A A.T + ridge I)^-1 (A tau + ridge u0)``;
    4. clipped to ``[0, 1]``.

    Controlled coordinates: the env's ``tracked_coordinates`` that some muscle spans (a moment arm above
    :data:`MIN_MOMENT_ARM` at reset), i.e. hips, knees and ankles; the pelvis coordinates (no muscle acts on
    them directly) are left out. The law has no balance term, so the model still falls eventually, but it
    stays up about 2-3 times longer than with zero excitation (from ``init='reference'``) and tracks the
    reference joint angles more closely, which gives gait-like observations.

    Args:
        env_id, env_kwargs: as :class:`SmoothedRandomExcitation` (use ``init='reference'``).
        kp: N m / rad. kd: N m s / rad. ridge: (N m)^2. baseline: ``u0``, excitation (1).
    """

    env_id: str
    env_kwargs: dict[str, Any]
    kp: float = 300.0
    kd: float = 30.0
    ridge: float = 1e3
    baseline: float = 0.05
    name: str = "reference"

    def __post_init__(self) -> None:
        for f in ("kp", "kd", "ridge", "baseline"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"reference policy {f} must be finite and >= 0, got {v}")
        if self.ridge == 0:
            raise ValueError("reference policy ridge must be > 0 (the 22 x 22 system is singular without it)")
        self._env: Any = None
        self.coordinates: tuple[str, ...] = ()

    def make_env(self, max_episode_steps: int) -> gym.Env:
        return _walk_env(self.env_id, self.env_kwargs, max_episode_steps)

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        u = env.unwrapped
        if u is not self._env:
            self._setup(u)

    def _setup(self, u: Any) -> None:
        p = u.physics
        m, L = p.model, u.observation_layout
        M = dense_actuator_moment(m, p.data)
        tracked = list(u.tracked_coordinates)
        coords = [c for c in tracked if np.abs(M[:, m.joint(c).dofadr[0]]).max() > MIN_MOMENT_ARM]
        if not coords:
            raise ValueError(f"no muscle spans any tracked coordinate of {self.env_id} ({tracked})")
        self._env, self.coordinates = u, tuple(coords)
        self._dof = np.array([m.joint(c).dofadr[0] for c in coords], dtype=np.intp)
        self._ref = np.array([tracked.index(c) for c in coords], dtype=np.intp)
        self._ipos = np.array([L.index("joint_pos", c) for c in coords], dtype=np.intp)
        self._ivel = np.array([L.index("joint_vel", c) for c in coords], dtype=np.intp)
        self._fmax = np.asarray(p.muscle_parameters.max_isometric_force, dtype=np.float64)
        self._eye = self.ridge * np.eye(m.nu)
        self._u0 = np.full(m.nu, self.ridge * self.baseline)

    def desired_torques(self, obs: Obs) -> FloatArray:
        """PD torques ``tau`` (N m), shape ``(c,)``, for the controlled :attr:`coordinates`."""
        q_ref, qd_ref = self._env.reference_state()
        q = obs[self._ipos].astype(np.float64)
        qd = obs[self._ivel].astype(np.float64)
        return self.kp * (q_ref[self._ref] - q) + self.kd * (qd_ref[self._ref] - qd)

    def act(self, obs: Obs) -> NDArray[np.float32]:
        p = self._env.physics
        A = -dense_actuator_moment(p.model, p.data)[:, self._dof] * self._fmax[:, None]
        u = np.linalg.solve(A @ A.T + self._eye, A @ self.desired_torques(obs) + self._u0)
        return np.clip(u, 0.0, 1.0).astype(np.float32)

    def describe(self) -> dict[str, Any]:
        return {"kind": self.name, "law": "u = clip((A A^T + ridge I)^-1 (A tau + ridge u0), 0, 1), "
                "tau = kp (q_ref - q) + kd (qd_ref - qd), A = -moment_arm * F_max",
                "kp": self.kp, "kd": self.kd, "ridge": self.ridge, "baseline": self.baseline,
                "coordinates": list(self.coordinates)}


@dataclass
class SB3Policy:
    """A saved SB3 policy (``musclewalk act train`` run folder), acting in its run's environment.

    The env id, env kwargs and action transform come from the run's ``config.json``; observations reach the
    model through the run's VecNormalize statistics (:meth:`LoadedRun.predict`).
    """

    run_dir: str
    deterministic: bool = True
    name: str = "sb3"

    def __post_init__(self) -> None:
        from musclewalk.envs.run_folder import load_run

        if not Path(self.run_dir).is_dir():
            raise FileNotFoundError(f"sb3 policy: run folder {self.run_dir} does not exist")
        self.run = load_run(self.run_dir)

    @property
    def env_id(self) -> str:
        return self.run.env_id

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return self.run.env_kwargs

    def make_env(self, max_episode_steps: int) -> gym.Env:
        return self.run.make_env(max_episode_steps=max_episode_steps)

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        if not self.deterministic:
            import torch

            torch.manual_seed(int(rng.integers(2**31)))

    def act(self, obs: Obs) -> NDArray[np.float32]:
        return np.asarray(self.run.predict(obs[None, :], deterministic=self.deterministic)[0], dtype=np.float32)

    def describe(self) -> dict[str, Any]:
        return {"kind": self.name, "run_dir": str(Path(self.run_dir).resolve()), "model": str(self.run.model_path),
                "deterministic": self.deterministic, "vecnormalize": self.run.vecnormalize is not None,
                "action_transform": self.run.action_transform}


def reflex_policy(params_path: str, env_kwargs: dict[str, Any] | None = None) -> Any:
    """The reflex controller (:class:`musclewalk.control.reflex.ReflexController`) of a parameter file, acting
    in the env the file names (``init='reference'`` and the file's ``env_kwargs``, updated with ``env_kwargs``)."""
    from musclewalk.control.params import ReflexParams
    from musclewalk.control.reflex import ReflexController

    p = ReflexParams.load(params_path)
    return ReflexController(p, p.env_id, {"init": "reference", **p.env_kwargs, **(env_kwargs or {})})
