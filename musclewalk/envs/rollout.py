"""One recorded episode of any policy in a walking env: what the reflex controller's gait checks, evaluation,
comparison, the notebook and rendering read (``musclewalk.evaluation.rollout`` re-exports this module).

A :class:`Rollout` holds ``n_frames = n_steps + 1`` frames (the reset state, then one per control step) of the
17 OpenSim coordinates (rad / m, ground frame), the reference at the same times, the 22 muscle activations and
fibre forces, and the two feet's ground reaction forces; plus ``n_steps`` values of each reward term (step
``k``'s reward belongs to frame ``k + 1``). It is stored as a compressed ``.npz`` (radians) and as an OpenSim
``.mot`` (degrees, the OpenSim GUI convention: :func:`musclewalk.motion.mot.table_from_rollout`).

:func:`episode_metrics` scores one rollout (tracking RMSE, speed, walking, heel strikes, stance, symmetry, muscle
read-outs) and :func:`summarise` aggregates those over episodes: ``act evaluate`` writes both, and training's
validation (``act train --eval-freq``) ranks policies by the same figures.
"""

from __future__ import annotations

import io
import os
import zipfile
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from musclewalk.atomic_io import atomic_write_bytes
from musclewalk.envs.walk import WalkEnv
from musclewalk.motion.gait_metrics import (
    DISPLACEMENTS,
    TABLE_MUSCLES,
    TRANSLATIONS,
    cumulative_rmse_deg,
    heel_strikes_from_grf,
    mean_bilateral,
    nanmean,
    per_dof_rmse,
    stance_fraction,
    step_symmetry_index,
)

FloatArray = NDArray[np.float64]

#: Logged ``info`` flags a rollout keeps once, not per step (:attr:`Rollout.sim_unstable`).
_EPISODE_FLAGS = ("sim_unstable",)
#: Reward terms recorded per step: ``reward`` (the env's scalar), then the per-step ``info`` terms the env
#: publishes (:attr:`WalkEnv.LOGGED_TERMS <musclewalk.envs.walk.WalkEnv.LOGGED_TERMS>`) but its flags.
REWARD_TERMS: tuple[str, ...] = ("reward", *(t for t in WalkEnv.LOGGED_TERMS if t not in _EPISODE_FLAGS))

#: The vertical component of the ground-frame force blocks (Y up).
VERTICAL = "y"


@dataclass
class Rollout:
    """A recorded episode (shapes with ``T = n_frames``, ``S = n_steps = T - 1``).

    Attributes:
        time: ``(T,)`` s since reset.
        phase: ``(T,)`` reference phase in cycles since the start (``phase0 + time / cycle_duration``).
        coordinate_names: the 17 OpenSim coordinates.
        free_coordinates: the model's unlocked ones (14 for the 3-D model).
        tracked_coordinates: those the imitation reward tracks.
        coordinates: ``(T, 17)`` rad / m, ground frame.
        reference: ``(T, 17)`` the reference mean cycle at ``phase`` (cumulative: ``pelvis_tx`` grows), rad / m.
        muscles: the 22 muscle names.
        activation: ``(T, 22)`` in [0, 1].
        fiber_force: ``(T, 22)`` N.
        grf_r, grf_l: ``(T, 3)`` N, ground reaction force on each foot, ground frame (x forward, y up).
        rewards: ``{term: (S,)}`` for :data:`REWARD_TERMS`.
        terminated, truncated, sim_unstable: how the episode ended.
        cycle_duration: the reference's mean cycle duration (s).
        seed: the reset seed.
    """

    time: FloatArray
    phase: FloatArray
    coordinate_names: tuple[str, ...]
    free_coordinates: tuple[str, ...]
    tracked_coordinates: tuple[str, ...]
    coordinates: FloatArray
    reference: FloatArray
    muscles: tuple[str, ...]
    activation: FloatArray
    fiber_force: FloatArray
    grf_r: FloatArray
    grf_l: FloatArray
    rewards: dict[str, FloatArray] = field(default_factory=dict)
    terminated: bool = False
    truncated: bool = False
    sim_unstable: bool = False
    cycle_duration: float = 1.0
    seed: int = 0

    @property
    def n_steps(self) -> int:
        return int(self.time.shape[0]) - 1

    @property
    def duration(self) -> float:
        """Episode duration (s): ``time[-1]``."""
        return float(self.time[-1])

    @property
    def total_reward(self) -> float:
        """Cumulative (undiscounted) reward of the episode."""
        return float(np.sum(self.rewards["reward"]))

    def coordinate(self, name: str) -> FloatArray:
        """``(T,)`` one coordinate, rad / m."""
        return self.coordinates[:, self.coordinate_names.index(name)]

    def reference_coordinate(self, name: str) -> FloatArray:
        """``(T,)`` the reference of one coordinate, rad / m."""
        return self.reference[:, self.coordinate_names.index(name)]

    def muscle(self, block: str, name: str) -> FloatArray:
        """``(T,)`` ``block`` (``"activation"`` or ``"fiber_force"``) of muscle ``name`` (``"soleus_r"``)."""
        return getattr(self, block)[:, self.muscles.index(name)]

    def vertical_grf(self, side: str) -> FloatArray:
        """``(T,)`` N, upward ground reaction on foot ``side`` (``"r"`` / ``"l"``)."""
        return (self.grf_r if side == "r" else self.grf_l)[:, 1]

    # -- storage ----------------------------------------------------------------------------------------
    def to_arrays(self) -> dict[str, np.ndarray]:
        arrays: dict[str, np.ndarray] = {
            "time": self.time, "phase": self.phase, "coordinates": self.coordinates, "reference": self.reference,
            "activation": self.activation, "fiber_force": self.fiber_force, "grf_r": self.grf_r,
            "grf_l": self.grf_l, "coordinate_names": np.array(self.coordinate_names),
            "free_coordinates": np.array(self.free_coordinates),
            "tracked_coordinates": np.array(self.tracked_coordinates), "muscles": np.array(self.muscles),
            "flags": np.array([self.terminated, self.truncated, self.sim_unstable]),
            "cycle_duration": np.array(self.cycle_duration), "seed": np.array(self.seed),
        }
        for k, v in self.rewards.items():
            arrays[f"reward_term/{k}"] = v
        return arrays

    def save_npz(self, path: str | os.PathLike[str]) -> Path:
        """Write a compressed ``.npz`` (radians) atomically."""
        buf = io.BytesIO()
        np.savez_compressed(buf, **self.to_arrays())  # type: ignore[arg-type]
        return atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load_npz(cls, path: str | os.PathLike[str]) -> Rollout:
        """Read a :meth:`save_npz` file; a missing one is a FileNotFoundError, a truncated or foreign one (an
        array missing or malformed) a ValueError naming it (:func:`musclewalk.configs.read_npz_arrays`)."""
        from musclewalk.configs import read_npz_arrays

        expected = "a rollout .npz as act evaluate writes it (Rollout.save_npz)"
        d = read_npz_arrays(path, _ROLLOUT_ARRAYS, expected)
        try:
            with np.load(path, allow_pickle=False) as z:
                rewards = {k.split("/", 1)[1]: np.asarray(z[k]) for k in z.files if k.startswith("reward_term/")}
            names = lambda k: tuple(str(x) for x in d[k])  # noqa: E731
            flags = d["flags"]
            return cls(
                time=d["time"], phase=d["phase"], coordinate_names=names("coordinate_names"),
                free_coordinates=names("free_coordinates"), tracked_coordinates=names("tracked_coordinates"),
                coordinates=d["coordinates"], reference=d["reference"], muscles=names("muscles"),
                activation=d["activation"], fiber_force=d["fiber_force"], grf_r=d["grf_r"], grf_l=d["grf_l"],
                rewards=rewards, terminated=bool(flags[0]), truncated=bool(flags[1]), sim_unstable=bool(flags[2]),
                cycle_duration=float(d["cycle_duration"]), seed=int(d["seed"]))
        except (OSError, ValueError, TypeError, IndexError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            raise ValueError(f"{path}: not a valid rollout file (expected {expected}): {type(exc).__name__}: "
                             f"{exc}") from exc

    def write_mot(self, path: str | os.PathLike[str], name: str = "rollout") -> Path:
        """Write the coordinates as an OpenSim ``.mot`` in degrees (``inDegrees=yes``), atomically."""
        from musclewalk.motion.mot import table_from_rollout, write_mot

        write_mot(path, table_from_rollout(self.time, self.coordinate_names, self.coordinates, name=name))
        return Path(path)


#: The arrays of a rollout .npz (besides its ``reward_term/<name>`` ones).
_ROLLOUT_ARRAYS = ("time", "phase", "coordinate_names", "free_coordinates", "tracked_coordinates", "coordinates",
                   "reference", "muscles", "activation", "fiber_force", "grf_r", "grf_l", "flags", "cycle_duration",
                   "seed")

Policy = Callable[[np.ndarray], np.ndarray]


def make_run_env(run: Any, env_overrides: dict[str, Any] | None = None, **kw: Any) -> Any:
    """The env of a :class:`~musclewalk.envs.run_folder.LoadedRun` with the episode limit it was trained with
    (``max_episode_steps`` of the run config) unless ``kw`` gives one; ``env_overrides`` replace some of the
    run's env_kwargs (:meth:`~musclewalk.envs.run_folder.LoadedRun.make_env`)."""
    kw.setdefault("max_episode_steps", run.config.max_episode_steps)
    return run.make_env(env_overrides, **kw)


def record_episode(env: Any, policy: Policy, seed: int = 0, max_steps: int | None = None,
                   on_frame: Callable[[Any], None] | None = None) -> Rollout:
    """Run one episode of ``policy`` (observation -> action) on ``env`` (a :func:`musclewalk.envs.make.make_env`
    env) from ``reset(seed=seed)`` and record it; ``max_steps`` caps the steps (default: until the env ends it).
    ``on_frame(env)`` is called after the reset and after every step (rendering)."""
    u = env.unwrapped
    L = u.observation_layout
    p = u.physics
    ref = u.reference
    act_s, fib_s = L["muscle_activation"].slice, L["muscle_fiber_force"].slice
    fr, fl = L["foot_r_force"].slice, L["foot_l_force"].slice
    ref_cols = [ref.index(c) for c in p.coordinates]
    obs, info = env.reset(seed=seed)
    phase0 = float(info.get("phase", 0.0))
    frames: dict[str, list[Any]] = {k: [] for k in ("time", "q", "act", "fib", "fr", "fl")}
    rewards: dict[str, list[float]] = {k: [] for k in REWARD_TERMS}

    def frame(o: np.ndarray, t: float) -> None:
        frames["time"].append(t)
        frames["q"].append(p.coordinate_values())
        frames["act"].append(np.array(o[act_s], dtype=np.float64))
        frames["fib"].append(np.array(o[fib_s], dtype=np.float64))
        frames["fr"].append(np.array(o[fr], dtype=np.float64))
        frames["fl"].append(np.array(o[fl], dtype=np.float64))
        if on_frame is not None:
            on_frame(env)

    frame(obs, 0.0)
    terminated = truncated = unstable = False
    k = 0
    while not (terminated or truncated) and (max_steps is None or k < max_steps):
        obs, r, terminated, truncated, info = env.step(policy(obs))
        k += 1
        unstable = bool(info.get("sim_unstable", False))
        rewards["reward"].append(float(r))
        for term in REWARD_TERMS[1:]:
            rewards[term].append(float(info.get(term, np.nan)))
        frame(obs, k * u.dt)
    time = np.asarray(frames["time"])
    phase = phase0 + time / ref.cycle_duration
    reference = ref.sample(phase, cumulative=True)[0][:, ref_cols]
    return Rollout(
        time=time, phase=phase, coordinate_names=tuple(p.coordinates), free_coordinates=tuple(p.free_coordinates),
        tracked_coordinates=tuple(u.tracked_coordinates), coordinates=np.asarray(frames["q"]), reference=reference,
        muscles=tuple(u.muscles), activation=np.asarray(frames["act"]), fiber_force=np.asarray(frames["fib"]),
        grf_r=np.asarray(frames["fr"]), grf_l=np.asarray(frames["fl"]),
        rewards={k2: np.asarray(v, dtype=np.float64) for k2, v in rewards.items()},
        terminated=bool(terminated), truncated=bool(truncated or (max_steps is not None and k >= max_steps)),
        sim_unstable=unstable, cycle_duration=float(ref.cycle_duration), seed=seed)


#: The walking criterion of ``walks_10s``: the speed band (m/s) and the shortest duration (s).
WALK_SPEED_M_S, WALK_DURATION_S = (1.0, 1.4), 10.0


def tracking_rmse_per_dof(r: Rollout, seconds: float | None = None) -> dict[str, float]:
    """Per-DoF RMSE of a rollout's free coordinates against the reference on the env's phase clock (rad, m for
    translations; :func:`~musclewalk.motion.gait_metrics.per_dof_rmse`), over the policy's frames ``1..n_steps``
    (the reset frame is the reference itself), or only those at ``time <= seconds``. ``pelvis_tx`` and
    ``pelvis_tz`` are compared as displacements from the reset state."""
    free = [r.coordinate_names.index(c) for c in r.free_coordinates]
    q = r.coordinates[:, free].copy()
    ref = r.reference[:, free].copy()
    for j, c in enumerate(r.free_coordinates):
        if c in DISPLACEMENTS:
            q[:, j] -= q[0, j]
            ref[:, j] -= ref[0, j]
    frames = _policy_frames(r, seconds)
    return per_dof_rmse(r.free_coordinates, q[frames], ref[frames], displacements=False)


def _policy_frames(r: Rollout, seconds: float | None = None) -> slice:
    """The frames the policy produced, ``1..n_steps`` (all of them for a rollout without steps), or those of them
    at ``time <= seconds``."""
    start = 1 if r.n_steps >= 1 else 0
    end = r.n_steps + 1 if seconds is None else int(np.searchsorted(r.time, seconds + 1e-9, side="right"))
    if end <= start:
        raise ValueError(f"no policy frame at time <= {seconds} s (the rollout's frames start at {r.time[start]} s)")
    return slice(start, end)


def episode_metrics(r: Rollout, grf_threshold: float = 50.0) -> dict[str, Any]:
    """Metrics of one rollout (defined in :data:`musclewalk.evaluation.evaluate.DEFINITIONS`, which writes them):
    cumulative and per-DoF RMSE (deg; m for translations) on the env's phase clock, speed (m/s), ``walks_10s``, heel
    strikes (s), stance fractions, step symmetry, summed muscle read-outs and mean reward terms."""
    steps = _policy_frames(r)
    per = tracking_rmse_per_dof(r)
    strikes = {s: heel_strikes_from_grf(r.time, r.vertical_grf(s), grf_threshold) for s in "rl"}
    tx = r.coordinate_names.index("pelvis_tx")
    speed = float((r.coordinates[-1, tx] - r.coordinates[0, tx]) / r.duration) if r.duration > 0 else float("nan")
    walks = (not r.terminated and not r.sim_unstable and r.duration >= WALK_DURATION_S - 1e-9
             and WALK_SPEED_M_S[0] <= speed <= WALK_SPEED_M_S[1])
    return {
        "seed": r.seed, "steps": r.n_steps, "duration_s": r.duration, "total_reward": r.total_reward,
        "speed_m_s": speed, "walks_10s": bool(walks),
        "terminated": r.terminated, "truncated": r.truncated, "sim_unstable": r.sim_unstable,
        "rmse_per_dof": per, "cumulative_rmse_deg": cumulative_rmse_deg(per),
        "activation_sum": mean_bilateral(r.muscles, r.activation[steps], TABLE_MUSCLES),
        "fiber_force_sum_N": mean_bilateral(r.muscles, r.fiber_force[steps], TABLE_MUSCLES),
        "heel_strikes_r": strikes["r"].tolist(), "heel_strikes_l": strikes["l"].tolist(),
        "stance_fraction_r": stance_fraction(r.time, r.vertical_grf("r"), strikes["r"], grf_threshold),
        "stance_fraction_l": stance_fraction(r.time, r.vertical_grf("l"), strikes["l"], grf_threshold),
        "step_symmetry_index": step_symmetry_index(strikes["r"], strikes["l"]),
        "reward_terms_per_step": {k: nanmean(v) for k, v in r.rewards.items()},
    }


def _mean_dict(ds: Sequence[dict[str, float]]) -> dict[str, float]:
    return {k: float(np.mean([d[k] for d in ds])) for k in ds[0]} if ds else {}


def summarise(episodes: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Aggregate :func:`episode_metrics` dicts: means (and standard deviations, ddof 0) over episodes."""
    if not episodes:
        raise ValueError("no episodes to summarise")
    dur = [e["duration_s"] for e in episodes]
    rew = [e["total_reward"] for e in episodes]
    cum = [e["cumulative_rmse_deg"] for e in episodes]
    per = _mean_dict([e["rmse_per_dof"] for e in episodes])
    return {
        "episodes": len(episodes),
        "mean_episode_duration_s": float(np.mean(dur)), "std_episode_duration_s": float(np.std(dur)),
        "mean_cumulative_reward": float(np.mean(rew)), "std_cumulative_reward": float(np.std(rew)),
        "cumulative_rmse_deg": float(np.mean(cum)), "std_cumulative_rmse_deg": float(np.std(cum)),
        "rmse_per_dof": per, "rmse_units": {c: ("m" if c in TRANSLATIONS else "deg") for c in per},
        "activation_sum": _mean_dict([e["activation_sum"] for e in episodes]),
        "fiber_force_sum_N": _mean_dict([e["fiber_force_sum_N"] for e in episodes]),
        "reward_terms_per_step": _mean_dict([e["reward_terms_per_step"] for e in episodes]),
        "heel_strikes_r": [len(e["heel_strikes_r"]) for e in episodes],
        "heel_strikes_l": [len(e["heel_strikes_l"]) for e in episodes],
        **{k: nanmean([e[k] for e in episodes]) for k in ("stance_fraction_r", "stance_fraction_l",
                                                             "step_symmetry_index")},
        "mean_speed_m_s": nanmean([e["speed_m_s"] for e in episodes]),
        "walking_10s": int(sum(e["walks_10s"] for e in episodes)),
        "walking_episodes": int(sum(len(e["heel_strikes_r"]) >= 2 or len(e["heel_strikes_l"]) >= 2
                                    for e in episodes)),
    }
