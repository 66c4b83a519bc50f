"""Tune the reflex controller with CMA-ES (``musclewalk control optimize``).

Cost of one candidate (multipliers ``x``), in the spirit of Song & Geyer's: each episode starts from the
reference gait at one phase of :attr:`OptimizeConfig.phases` (``init='reference'``, every muscle at
``init_activation``), runs at most ``episode_s`` seconds and ends early on a fall (the env's termination);
its cost (:func:`episode_cost`) is

    fall_weight (1 - t / T)                         surviving the whole episode dominates
    + speed_weight |v - v_target|                   v: mean forward pelvis speed over the episode (m/s)
    + effort_weight mean_t sum_m a_m(t)^2            activation squared, summed over the 22 muscles
    + symmetry_weight SI                            step-time symmetry index (1 with fewer than 2 steps a side)
    + lean_weight mean_t [|lean(t)| - lean_free]+   trunk lean beyond lean_free (rad)
    + gait_weight RMSE_cycles                       hip / knee / ankle gait cycles (between heel strikes of
                                                    each foot) against the reference's mean cycle (deg;
                                                    60 deg with fewer than 2 strikes)
    + stance_weight |stance_fraction - 0.6|         mean over feet (0.6 with fewer than 2 strikes)
    + drift_weight max_t |z(t) - z(0)|              lateral pelvis excursion (m; 3-D)
    + yaw_weight max_t |yaw(t) - yaw(0)|            pelvis heading excursion (rad; 3-D)
    + flat_weight |flat_fraction - 0.4|             share of stance with heel and toes both loaded, mean over
                                                    feet (humans: foot flat from ~15 % to ~55 % of stance)
    + heel_weight mean_strikes [heel_pitch - pitch]+ how far the foot lands short of toes-up by heel_pitch (rad;
                                                    pitch: the calcaneus' angle about z at each heel strike, as
                                                    ``control evaluate``'s heel-strike-first share reads it)
    + heel_worst_weight max_strikes [heel_pitch - pitch]+  the same for the worst strike of either foot: one
                                                    flat landing among twenty (often the first, from the
                                                    start state) barely moves the mean
    + clock_weight RMSE_clock                       hip / knee / ankle against the reference on the episode's
                                                    own clock (deg; :func:`clock_rmse`)
    + knee_weight [knee_peak - knee_peak_max]+      mean over feet of the mean swing peak of knee flexion beyond
                                                    knee_peak_max (deg; as ``control evaluate``'s
                                                    knee_swing_peak; nothing for a foot with fewer than 2 strikes)
    + cadence_weight |T_stride - T_cycle|           mean stride time (heel strike to heel strike of one foot)
                                                    against the reference's cycle duration (s; the whole T_cycle
                                                    with fewer than 2 strikes a foot): smooth where the clock
                                                    term is flat (out of phase, any cadence drifts alike);
                                                    ``stride_time`` replaces T_cycle (a cadence reached in
                                                    steps, each stage a little nearer the reference's)

and the candidate's cost is the mean over its starts. With ``phase_jitter`` j > 0 the starts are drawn anew
every generation (:func:`generation_phases`: each phase moved by U(-j, j) of a cycle, one draw for the whole
population, seeded by ``seed`` and the generation): a controller tuned on fixed starts learns those few
trajectories (a start 1e-16 of a cycle away can fall), one tuned on moving starts must walk from all of them.
With ``reset_noise`` s > 0 every start is also perturbed: the env adds U(-s, s) (rad, rad/s) to each free
rotational coordinate and its speed at the reset (``reset_noise_scale``), from a reset seed drawn anew every
generation (:func:`generation_reset_seeds`). With ``excitation_noise`` sd > 0 every excitation of a start is
perturbed by Gaussian noise (:func:`excitation_noise`, clipped to [0, 1]); with ``noisy_starts`` K only the last
K starts are, so one cost charges both walking under noise and walking without it. With either jitter or reset
noise, the best so far is re-evaluated on every generation's starts and its cost is the mean of its evaluations
(a lucky draw does not keep a candidate best; a challenger replaces it when its one cost is lower). With
``fall_survival_only`` a fallen episode costs only ``fall_weight (1.2 - t / T) + speed_weight |v - v_target|``:
while nothing walks yet (3-D from a 2-D start) the gait-quality terms then cannot outweigh a longer survival,
and every fall costs more than any walk whose quality terms stay under fall_weight / 5. CMA-ES (``cma``, bounds
from the parameter table) asks a population, the population is evaluated in parallel (a process pool of
``workers``, or Ray with ``ray_address``), and after every generation the run folder gets, each written
atomically (temporary file, then ``os.replace``):

    RUN/config.json      the resolved OptimizeConfig (the run's single source of truth; a re-run must agree)
    RUN/state.pkl        CMA-ES object, numpy's global RNG state (CMA-ES samples from it), best so far, log
    RUN/log.csv          one row per generation (wall minutes, episodes, best cost / survival / speed, sigma)
    RUN/best.json        best parameters so far (a ReflexParams file, with provenance)
    RUN/curve.png        learning curve: wall minutes vs best survival and speed (at the end, and every 10)

Re-running the same command on the folder resumes from state.pkl (after a kill -9 too: at most the
generation in flight is lost); ``generations``, ``max_minutes``, ``workers``, ``ray_address`` and
``progress`` may differ on a resume, nothing else.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import pickle
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from musclewalk.configs import (
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    dataclass_from_dict,
    read_json_object,
)
from musclewalk.control import params as P
from musclewalk.control.params import ReflexParams
from musclewalk.motion.gait_metrics import (
    heel_strikes_from_grf,
    knee_swing_peak,
    mean_stride_time,
    nanmean,
    segment_cycles,
    stance_fraction,
    step_symmetry_index,
)

FloatArray = NDArray[np.float64]

CONFIG_FILE, STATE_FILE, LOG_FILE = "config.json", "state.pkl", "log.csv"
BEST_FILE, CURVE_FILE = "best.json", "curve.png"
#: Fields a resumed run may change (they do not change what is computed).
RESUMABLE = ("generations", "max_minutes", "workers", "ray_address", "progress")
LOG_COLUMNS = ("generation", "episodes", "wall_min", "best_cost", "best_duration_s", "best_speed", "gen_best_cost",
               "gen_best_duration_s", "gen_best_speed", "gen_median_cost", "sigma")


def env_id_for(env: str) -> str:
    """``Walk2D`` / ``Walk3D`` (the current versions, :data:`musclewalk.envs.CURRENT_ENV_IDS`: Walk2D-v2,
    Walk3D-v3) or a full id (``musclewalk/Walk3D-v1``) to a registered id."""
    if "/" in env:
        return env
    if env in ("Walk2D", "Walk3D"):
        from musclewalk.envs import CURRENT_ENV_IDS

        return CURRENT_ENV_IDS[env]
    if env.startswith(("Walk2D-", "Walk3D-")):
        return f"musclewalk/{env}"
    raise ValueError(f"--env must be Walk2D, Walk3D or an env id (musclewalk/Walk3D-v1), got {env!r}")


@dataclass(frozen=True)
class OptimizeConfig:
    """``musclewalk control optimize``: one CMA-ES run (single source of defaults and CLI help)."""

    env: str = field(default="Walk2D", metadata={
        "help": "Walk2D or Walk3D (the current envs: Walk2D-v2, Walk3D-v3) or a full env id such as "
                "musclewalk/Walk3D-v1"})
    speed: float = field(default=1.25, metadata={"help": "target mean forward speed (m/s)"})
    seed: int = field(default=0, metadata={"help": "CMA-ES seed (numpy's global RNG; episodes are deterministic)"})
    init_params: str | None = field(default=None, metadata={
        "help": "parameter file to start from (a 2-D file starts 3-D with nominal frontal parameters); none: nominal"})
    sigma0: float = field(default=0.1, metadata={"help": "initial CMA-ES step size (multiplier units)"})
    frontal_sigma: float | None = field(default=None, metadata={
        "help": "initial step size of the 10 frontal and steering parameters (3-D; none: sigma0)"})
    popsize: int = field(default=16, metadata={"help": "CMA-ES population per generation"})
    generations: int = field(default=100, metadata={"help": "stop after this many generations"})
    max_minutes: float | None = field(default=None, metadata={"help": "stop after this much wall time (min)"})
    episode_s: float = field(default=10.0, metadata={"help": "episode length T (s)"})
    phases: tuple[float, ...] = field(default=(0.0,), metadata={
        "help": "reference phases the episodes of each candidate start at (several: robustness)"})
    phase_jitter: float = field(default=0.0, metadata={
        "help": "move every start phase by U(-j, j) cycles, drawn anew each generation (robustness; 0: fixed)"})
    excitation_noise: float = field(default=0.0, metadata={
        "help": "robustness: Gaussian noise (sd, excitation units) added to every excitation each control step; one "
                "draw per start, seeded by (seed, start phase), so a generation's candidates meet the same noise"})
    noisy_starts: int | None = field(default=None, metadata={
        "help": "with excitation_noise: only the last K of the starts meet the noise, the others run clean, so a "
                "walker can neither fall without the noise nor rely on it (none: every start)"})
    reset_noise: float = field(default=0.0, metadata={
        "help": "robustness: perturb every start by U(-s, s) (rad, rad/s) on each free rotational coordinate and its "
                "speed (the env's reset_noise_scale), with reset seeds drawn anew each generation (seeded by seed and "
                "generation; one draw for the whole population); 0: the reference state exactly"})
    init_activation: float = field(default=0.1, metadata={
        "help": "every muscle's activation at reset (the stance leg's force feedback needs > 0 to start)"})
    reference: str = field(default="overground", metadata={
        "help": "reference motion the episodes start from and the gait term compares with: 'overground', "
                "'treadmill' or a gait14dof22musc .mot (musclewalk motion convert)"})
    fall_weight: float = field(default=100.0, metadata={"help": "cost of falling at once (times 1 - t/T)"})
    speed_weight: float = field(default=20.0, metadata={"help": "cost per m/s of mean speed error"})
    effort_weight: float = field(default=0.2, metadata={"help": "cost per unit of mean sum of activation^2"})
    symmetry_weight: float = field(default=10.0, metadata={"help": "cost per unit of step symmetry index"})
    lean_weight: float = field(default=20.0, metadata={"help": "cost per rad of mean trunk lean beyond lean_free"})
    lean_free: float = field(default=0.1, metadata={"help": "trunk lean (rad) that costs nothing"})
    gait_weight: float = field(default=0.0, metadata={
        "help": "cost per deg of hip / knee / ankle gait-cycle RMSE against the reference (0: off)"})
    clock_weight: float = field(default=0.0, metadata={
        "help": "cost per deg of hip / knee / ankle RMSE against the reference on the episode's own clock (from its "
                "start phase, as act evaluate's cumulative RMSE: charges cadence and phase drift; 0: off)"})
    cadence_weight: float = field(default=0.0, metadata={
        "help": "cost per s of |mean stride time - the reference's cycle duration| (0: off): steers the cadence "
                "toward the reference's, which the clock term only rewards once it is nearly matched"})
    stride_time: float | None = field(default=None, metadata={
        "help": "the cadence term's target stride time (s); none: the reference's cycle duration"})
    stance_weight: float = field(default=0.0, metadata={
        "help": "cost per unit of |stance fraction - 0.6| (0: off)"})
    drift_weight: float = field(default=0.0, metadata={
        "help": "cost per m of the largest lateral pelvis excursion from the start (3-D; 0: off)"})
    flat_weight: float = field(default=0.0, metadata={
        "help": "cost per unit of |foot-flat fraction of stance - 0.4| (heel and toe spheres both loaded; 0: off)"})
    yaw_weight: float = field(default=0.0, metadata={
        "help": "cost per rad of the largest pelvis yaw (heading) excursion from the start (3-D; 0: off)"})
    heel_weight: float = field(default=0.0, metadata={
        "help": "cost per rad of the mean shortfall of the foot's pitch at heel strike below heel_pitch (a foot "
                "landing flat or toes first pays; 0: off)"})
    heel_worst_weight: float = field(default=0.0, metadata={
        "help": "cost per rad of the worst strike's shortfall of foot pitch below heel_pitch, over both feet (every "
                "strike, the first one included, lands heel first; 0: off)"})
    knee_weight: float = field(default=0.0, metadata={
        "help": "cost per deg of the mean swing peak of knee flexion beyond knee_peak_max (mean over the feet; "
                "0: off)"})
    knee_peak_max: float = field(default=70.0, metadata={
        "help": "swing knee flexion peak (deg) that costs nothing (issue 12's band is 45-70, humans about 60-70)"})
    heel_pitch: float = field(default=0.1, metadata={
        "help": "foot pitch at heel strike (rad, toes up; calcaneus angle about z) that costs nothing"})
    frontal_assist: float = field(default=0.0, metadata={
        "help": "3-D curriculum: the env's virtual frontal-plane assistance (WalkConfig.frontal_assist; 1: nearly "
                "planar) during the episodes; tune again at 0 before calling the result a walk"})
    fall_survival_only: bool = field(default=False, metadata={
        "help": "a fallen episode costs fall_weight (1.2 - t/T) + the speed term only (no gait-quality terms)"})
    workers: int = field(default=2, metadata={"help": "worker processes (1: evaluate in this process)"})
    ray_address: str | None = field(default=None, metadata={
        "help": "evaluate on a Ray cluster at this address ('auto', 'ray://host:10001'); needs the ray extra"})
    progress: bool = field(default=True, metadata={"help": "show a progress bar"})

    def __post_init__(self) -> None:
        env_id_for(self.env)
        object.__setattr__(self, "phases", tuple(float(p) for p in self.phases))
        for name in ("popsize", "generations", "workers"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"OptimizeConfig.{name} must be an integer >= 1, got {v!r}")
        if self.popsize < 2:
            raise ValueError(f"OptimizeConfig.popsize must be >= 2, got {self.popsize}")
        for name in ("speed", "sigma0", "episode_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"OptimizeConfig.{name} must be > 0, got {v!r}")
        for name in ("fall_weight", "speed_weight", "effort_weight", "symmetry_weight", "lean_weight", "lean_free",
                     "gait_weight", "stance_weight", "drift_weight", "yaw_weight", "flat_weight", "frontal_assist",
                     "clock_weight", "cadence_weight", "heel_weight", "heel_pitch", "knee_weight", "knee_peak_max",
                     "heel_worst_weight"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"OptimizeConfig.{name} must be finite and >= 0, got {v!r}")
        if self.frontal_sigma is not None and not self.frontal_sigma > 0:
            raise ValueError(f"OptimizeConfig.frontal_sigma must be > 0 or none, got {self.frontal_sigma!r}")
        if self.max_minutes is not None and not self.max_minutes > 0:
            raise ValueError(f"OptimizeConfig.max_minutes must be > 0 or none, got {self.max_minutes!r}")
        if self.stride_time is not None and not (math.isfinite(self.stride_time) and 0.3 <= self.stride_time <= 3.0):
            raise ValueError(f"OptimizeConfig.stride_time must be in [0.3, 3] s or none, got {self.stride_time!r}")
        self._check_starts()

    def _check_starts(self) -> None:
        """The fields that set the episodes' starts and their perturbations."""
        if not self.phases:
            raise ValueError("OptimizeConfig.phases needs at least one starting phase")
        if not (isinstance(self.phase_jitter, (int, float)) and 0.0 <= self.phase_jitter <= 0.5):
            raise ValueError(f"OptimizeConfig.phase_jitter must be in [0, 0.5] cycles, got {self.phase_jitter!r}")
        if not (isinstance(self.excitation_noise, (int, float)) and 0.0 <= self.excitation_noise <= 0.5):
            raise ValueError(f"OptimizeConfig.excitation_noise must be in [0, 0.5], got {self.excitation_noise!r}")
        k = self.noisy_starts
        if k is not None and (isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= len(self.phases)):
            raise ValueError(f"OptimizeConfig.noisy_starts must be an integer in [1, {len(self.phases)}] (the number "
                             f"of starts) or none, got {k!r}")
        if not (isinstance(self.reset_noise, (int, float)) and 0.0 <= self.reset_noise <= 0.5):
            raise ValueError(f"OptimizeConfig.reset_noise must be in [0, 0.5] (rad, rad/s), got {self.reset_noise!r}")
        if not 0.0 <= self.init_activation <= 1.0:
            raise ValueError(f"OptimizeConfig.init_activation must be in [0, 1], got {self.init_activation!r}")

    @property
    def env_id(self) -> str:
        return env_id_for(self.env)

    @property
    def dimension(self) -> int:
        return 2 if "Walk2D" in self.env_id else 3

    @property
    def env_kwargs(self) -> dict[str, Any]:
        kw: dict[str, Any] = {"init": "reference", "init_activation": self.init_activation}
        if self.reference != "overground":  # the env's default; parameter files of overground runs stay as they were
            kw["reference"] = self.reference
        if self.frontal_assist > 0:
            kw["frontal_assist"] = self.frontal_assist
        return kw

    @property
    def episode_env_kwargs(self) -> dict[str, Any]:
        """The episodes' env keywords: :attr:`env_kwargs` (what a tuned parameter file keeps) and, with
        ``reset_noise`` > 0, the env's ``reset_noise_scale``."""
        kw = self.env_kwargs
        if self.reset_noise > 0:
            kw["reset_noise_scale"] = float(self.reset_noise)
        return kw

    def start_noise(self, index: int, starts: int) -> float:
        """The excitation noise sd of start ``index`` (0-based) of ``starts``: ``excitation_noise`` for the last
        ``noisy_starts`` of them (all when it is none), 0 for the others."""
        k = starts if self.noisy_starts is None else min(self.noisy_starts, starts)
        return float(self.excitation_noise) if index >= starts - k else 0.0

    @property
    def robust_starts(self) -> bool:
        """The starts change every generation (``phase_jitter`` or ``reset_noise`` > 0): the best is re-evaluated."""
        return self.phase_jitter > 0 or self.reset_noise > 0

    @property
    def max_episode_steps(self) -> int:
        return int(round(self.episode_s / 0.01))

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["phases"] = list(self.phases)
        return d

    @classmethod
    def from_dict(cls, raw: dict[str, Any], source: str = "config") -> OptimizeConfig:
        """Build from a JSON object (:func:`musclewalk.configs.dataclass_from_dict`): an unknown field, or a value
        the checks refuse, is a ValueError naming ``source``; a ``phases`` list becomes a tuple."""
        return dataclass_from_dict(cls, raw, source)


# -- one episode --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EpisodeRecord:
    """What the cost needs of one episode (control steps of ``dt``; arrays of shape ``(n,)`` per step).

    Attributes:
        dt: s per step. horizon_s: the episode limit T (s). fell: ended by the env's termination.
        x: forward pelvis position (m, ground frame), steps 0..n. lean: trunk forward lean (rad; the torso's
            pitch, minus its Euler angle about z, as ``control evaluate`` measures it).
        effort: sum over muscles of activation^2 (1). grf_r, grf_l: vertical ground reaction (N).
        unstable: the physics blew up (counts as a fall).
        joints: ``{"knee_angle_r": (n,) rad, ...}`` hip flexion, knee and ankle angles of both legs.
        z: lateral pelvis position (m, ground frame, rightward), steps 0..n (empty: not recorded).
        yaw: pelvis rotation (heading, rad), steps 0..n (empty: not recorded, or planar).
        foot_loads: ``{"heel_r": (n,) N, "toe_r": ..., "heel_l": ..., "toe_l": ...}`` normal force on the heel
            sphere and on the toe spheres together (empty: not recorded).
        foot_pitch: ``{"r": (n,) rad, "l": ...}`` the calcaneus' angle about z (toes up > 0) on the same steps as
            the ground reactions (empty: not recorded).
    """

    dt: float
    horizon_s: float
    fell: bool
    x: FloatArray
    lean: FloatArray
    effort: FloatArray
    grf_r: FloatArray
    grf_l: FloatArray
    unstable: bool = False
    joints: dict[str, FloatArray] = field(default_factory=dict)
    z: FloatArray = field(default_factory=lambda: np.zeros(0))
    yaw: FloatArray = field(default_factory=lambda: np.zeros(0))
    foot_loads: dict[str, FloatArray] = field(default_factory=dict)
    foot_pitch: dict[str, FloatArray] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return (len(self.x) - 1) * self.dt


@dataclass(frozen=True)
class EpisodeResult:
    """Summary and cost of one episode (s, m/s, 1)."""

    phase: float
    duration: float
    fell: bool
    speed: float
    effort: float
    symmetry: float
    lean: float
    cost: float
    gait_rmse: float = float("nan")
    stance_fraction: float = float("nan")
    drift: float = 0.0
    yaw: float = 0.0
    flat_fraction: float = float("nan")
    clock_rmse: float = float("nan")
    #: The env's reset seed (it draws the start's perturbation when ``reset_noise`` > 0).
    reset_seed: int = 0
    #: Mean shortfall (rad) of the foot's pitch at heel strike below ``heel_pitch``, mean over the feet.
    heel_shortfall: float = float("nan")
    #: Mean stride time (s, :func:`stride_time`); NaN with fewer than 2 heel strikes of each foot.
    stride_time: float = float("nan")
    #: Mean swing peak of knee flexion (deg, :func:`knee_peak`); NaN with fewer than 2 heel strikes of each foot.
    knee_peak: float = float("nan")


#: A sphere counts as loaded above this normal force (N).
SPHERE_LOAD = 20.0
TARGET_FLAT = 0.4


def flat_fraction(rec: EpisodeRecord) -> float:
    """Share of stance steps (foot loaded above :data:`SPHERE_LOAD`) on which the heel and the toes are both
    loaded, mean over the feet; NaN without recorded loads, 0 for a foot never loaded."""
    if not rec.foot_loads:
        return float("nan")
    out = []
    for s in ("r", "l"):
        heel, toe = rec.foot_loads[f"heel_{s}"] > SPHERE_LOAD, rec.foot_loads[f"toe_{s}"] > SPHERE_LOAD
        stance = heel | toe
        out.append(float(np.sum(heel & toe) / np.sum(stance)) if stance.any() else 0.0)
    return float(np.mean(out))


def heel_shortfall(rec: EpisodeRecord, heel_pitch: float, worst: bool = False) -> float:
    """Mean over heel strikes of ``max(heel_pitch - pitch, 0)`` (rad), mean over the feet: how far the foot lands
    short of toes-up by ``heel_pitch``. Strikes as :func:`step_symmetry` finds them, the pitch interpolated at each;
    NaN without a recorded pitch, ``heel_pitch`` (the whole) for a foot without strikes. ``worst``: the largest
    shortfall of any strike of either foot instead of the means."""
    if not rec.foot_pitch:
        return float("nan")
    t = np.arange(len(rec.grf_r)) * rec.dt
    out = []
    for s, grf in (("r", rec.grf_r), ("l", rec.grf_l)):
        st = heel_strikes_from_grf(t, grf)
        pitch = np.interp(st, t, rec.foot_pitch[s]) if st.size else np.zeros(0)
        short = np.maximum(heel_pitch - pitch, 0.0)
        out.append(float((np.max if worst else np.mean)(short)) if st.size else float(heel_pitch))
    return float((max if worst else np.mean)(out))


def step_symmetry(rec: EpisodeRecord) -> float:
    """Step-time symmetry index of the episode (:func:`musclewalk.motion.gait_metrics.step_symmetry_index`);
    NaN with fewer than one step each side."""
    t = np.arange(len(rec.grf_r)) * rec.dt
    return step_symmetry_index(heel_strikes_from_grf(t, rec.grf_r), heel_strikes_from_grf(t, rec.grf_l))


def stride_time(rec: EpisodeRecord) -> float:
    """Mean stride time (s): the mean interval between successive heel strikes of one foot (strikes as
    :func:`step_symmetry` finds them), mean over the feet with at least 2 strikes; NaN if neither has."""
    t = np.arange(len(rec.grf_r)) * rec.dt
    per_foot = [mean_stride_time(heel_strikes_from_grf(t, g)) for g in (rec.grf_r, rec.grf_l)]
    return nanmean(per_foot)


def knee_peak(rec: EpisodeRecord) -> float:
    """Mean over the feet of the mean swing peak of knee flexion (deg,
    :func:`musclewalk.motion.gait_metrics.knee_swing_peak`), from the episode's strikes; NaN when no foot has 2."""
    t = np.arange(len(rec.grf_r)) * rec.dt + rec.dt
    return nanmean([knee_swing_peak(t, np.rad2deg(rec.joints[f"knee_angle_{s}"]), heel_strikes_from_grf(t, g))
                    for s, g in (("r", rec.grf_r), ("l", rec.grf_l))])


#: Joints whose gait cycles the ``gait_weight`` term compares with the reference.
GAIT_JOINTS = ("hip_flexion", "knee_angle", "ankle_angle")
#: The RMSE (deg) charged for a foot with fewer than 2 heel strikes.
NO_CYCLE_RMSE = 60.0
TARGET_STANCE = 0.6


def gait_terms(rec: EpisodeRecord, reference: dict[str, FloatArray] | None) -> tuple[float, float]:
    """(mean gait-cycle RMSE in deg over GAIT_JOINTS and both feet, mean stance fraction) of an episode.

    ``reference``: ``{joint: (101,) deg}`` right-leg mean cycle from heel strike (left cycles compare with it).
    A foot with fewer than 2 strikes counts :data:`NO_CYCLE_RMSE` and a stance fraction of 0.
    """
    t = np.arange(len(rec.grf_r)) * rec.dt + rec.dt
    errs, sfs = [], []
    for s, grf in (("r", rec.grf_r), ("l", rec.grf_l)):
        st = heel_strikes_from_grf(t, grf)
        if st.size < 2:
            errs += [NO_CYCLE_RMSE] * len(GAIT_JOINTS)
            sfs.append(0.0)
            continue
        sfs.append(stance_fraction(t, grf, st))
        if reference is None:
            continue
        for j in GAIT_JOINTS:
            cyc = segment_cycles(t, np.rad2deg(rec.joints[f"{j}_{s}"]), st, 101)
            errs.append(float(np.mean(np.sqrt(np.mean((cyc - reference[j]) ** 2, axis=1)))))
    return (float(np.mean(errs)) if errs else float("nan")), float(np.mean(sfs))


def clock_rmse(rec: EpisodeRecord, phase: float, reference: Any) -> float:
    """RMSE (deg) of the GAIT_JOINTS of both legs against ``reference`` (a
    :class:`~musclewalk.motion.reference.ReferenceMotion`) on the episode's own clock: step ``k`` (after ``k``
    control steps, k = 1..n) against the reference at phase ``phase + k dt / cycle_duration``, mean over the 6
    joints; NaN for an episode without steps. This is how ``act evaluate`` measures a policy's tracking, so a
    walker whose cadence differs from the reference's drifts out of phase and pays for it."""
    n = len(next(iter(rec.joints.values()))) if rec.joints else 0
    if n == 0:
        return float("nan")
    ph = phase + np.arange(1, n + 1) * rec.dt / reference.cycle_duration
    pos, _ = reference.sample(ph)
    errs = [float(np.sqrt(np.mean((rec.joints[f"{j}_{s}"] - pos[:, reference.index(f"{j}_{s}")]) ** 2)))
            for j in GAIT_JOINTS for s in "rl"]
    return float(np.rad2deg(np.mean(errs)))


def episode_cost(rec: EpisodeRecord, cfg: OptimizeConfig, phase: float = 0.0,
                 reference: dict[str, FloatArray] | None = None, reset_seed: int = 0) -> EpisodeResult:
    """The cost of one episode (module docstring); pure. ``reference``: see :func:`gait_terms` (needed only
    with ``gait_weight`` > 0)."""
    t = rec.duration
    speed = (float(rec.x[-1] - rec.x[0]) / t) if t > 0 else 0.0
    effort = float(np.mean(rec.effort)) if len(rec.effort) else 0.0
    sym = step_symmetry(rec)
    lean = float(np.mean(np.maximum(np.abs(rec.lean) - cfg.lean_free, 0.0))) if len(rec.lean) else 0.0
    survived = min(t / rec.horizon_s, 1.0) if not (rec.fell or rec.unstable) else min(t / rec.horizon_s, 1.0 - 1e-9)
    cost = (cfg.fall_weight * (1.0 - survived) + cfg.speed_weight * abs(speed - cfg.speed) + cfg.effort_weight * effort
            + cfg.symmetry_weight * (1.0 if math.isnan(sym) else sym) + cfg.lean_weight * lean)
    drift = float(np.max(np.abs(rec.z - rec.z[0]))) if len(rec.z) else 0.0
    yaw = float(np.max(np.abs(rec.yaw - rec.yaw[0]))) if len(rec.yaw) else 0.0
    flat = flat_fraction(rec)
    cost += cfg.drift_weight * drift + cfg.yaw_weight * yaw
    if cfg.flat_weight > 0:
        cost += cfg.flat_weight * abs((0.0 if math.isnan(flat) else flat) - TARGET_FLAT)
    heel = heel_shortfall(rec, cfg.heel_pitch)
    if cfg.heel_weight > 0:
        cost += cfg.heel_weight * (cfg.heel_pitch if math.isnan(heel) else heel)
    if cfg.heel_worst_weight > 0:
        worst = heel_shortfall(rec, cfg.heel_pitch, worst=True)
        cost += cfg.heel_worst_weight * (cfg.heel_pitch if math.isnan(worst) else worst)
    g_rmse, sf = float("nan"), float("nan")
    c_rmse = float("nan")
    if cfg.clock_weight > 0:
        c_rmse = clock_rmse(rec, phase, reference_motion(cfg.reference))
        cost += cfg.clock_weight * (NO_CYCLE_RMSE if math.isnan(c_rmse) else c_rmse)
    knee = knee_peak(rec) if rec.joints else float("nan")
    if cfg.knee_weight > 0 and not math.isnan(knee):
        cost += cfg.knee_weight * max(knee - cfg.knee_peak_max, 0.0)
    stride = stride_time(rec)
    if cfg.cadence_weight > 0:
        cycle = reference_motion(cfg.reference).cycle_duration if cfg.stride_time is None else cfg.stride_time
        cost += cfg.cadence_weight * (cycle if math.isnan(stride) else abs(stride - cycle))
    fell = bool(rec.fell or rec.unstable)
    if fell and cfg.fall_survival_only:
        cost = cfg.fall_weight * (1.2 - survived) + cfg.speed_weight * abs(speed - cfg.speed)
    elif cfg.gait_weight > 0 or cfg.stance_weight > 0:
        if cfg.gait_weight > 0 and reference is None:
            raise ValueError("gait_weight > 0 needs the reference gait cycles")
        g_rmse, sf = gait_terms(rec, reference if cfg.gait_weight > 0 else None)
        cost += cfg.stance_weight * abs(sf - TARGET_STANCE)
        if cfg.gait_weight > 0:
            cost += cfg.gait_weight * g_rmse
    return EpisodeResult(phase, t, bool(rec.fell or rec.unstable), speed, effort, sym, lean, float(cost), g_rmse, sf,
                         drift, yaw, flat, c_rmse, int(reset_seed), heel, stride, knee)


_REFERENCES: dict[str, dict[str, FloatArray]] = {}
_MOTIONS: dict[str, Any] = {}


def reference_motion(name: str = "overground") -> Any:
    """The :class:`~musclewalk.motion.reference.ReferenceMotion` ``name`` (``load_reference``; cached per process)."""
    if name not in _MOTIONS:
        from musclewalk.envs.walk import load_reference

        _MOTIONS[name] = load_reference(name)
    return _MOTIONS[name]


def reference_cycles(name: str = "overground") -> dict[str, FloatArray]:
    """``{joint: (101,) deg}`` the reference's right-leg mean cycle of GAIT_JOINTS (cached per process)."""
    if name not in _REFERENCES:
        ref = reference_motion(name)
        pos, _ = ref.sample(np.linspace(0.0, 1.0, 101))
        _REFERENCES[name] = {j: np.rad2deg(pos[:, ref.index(f"{j}_r")]) for j in GAIT_JOINTS}
    return _REFERENCES[name]


_ENVS: dict[str, Any] = {}


def _env(env_id: str, env_kwargs: dict[str, Any], steps: int) -> Any:
    key = json.dumps([env_id, env_kwargs, steps], sort_keys=True)
    if key not in _ENVS:
        import gymnasium as gym

        import musclewalk.envs  # noqa: F401

        _ENVS[key] = gym.make(env_id, max_episode_steps=steps, **env_kwargs)
    return _ENVS[key]


def excitation_noise(sd: float, seed: int, phase: float, steps: int, n: int, reset_seed: int = 0) -> FloatArray:
    """The noise of one episode, shape ``(steps, n)`` (excitation units): N(0, sd^2) per control step and muscle
    from a generator seeded by ``(seed, round(phase * 1e9))``, and ``reset_seed`` when it is not 0 (so two starts
    at the same phase with different reset seeds meet different noise). Pure: every candidate meets the same
    noise at the same start, and a resumed run the same as before (zeros for ``sd`` 0)."""
    if sd <= 0:
        return np.zeros((steps, n))
    key = [int(seed), int(round(phase * 1e9))] + ([int(reset_seed)] if reset_seed else [])
    rng = np.random.default_rng(key)
    return sd * rng.standard_normal((steps, n))


def run_episode(params: ReflexParams, env_id: str, env_kwargs: dict[str, Any], episode_s: float,
                phase: float, noise_sd: float = 0.0, noise_seed: int = 0, reset_seed: int = 0) -> EpisodeRecord:
    """One episode of the reflex controller from the reference at ``phase`` (env cached per process; reset with
    ``reset_seed``, which draws the start's perturbation when ``env_kwargs`` has a ``reset_noise_scale``); with
    ``noise_sd`` > 0 the noise :func:`excitation_noise` of ``(noise_seed, phase, reset_seed)`` is added to its
    excitations (then clipped to [0, 1])."""
    from musclewalk.control.reflex import ReflexController

    steps = int(round(episode_s / 0.01))
    env = _env(env_id, env_kwargs, steps)
    u = env.unwrapped
    L = u.observation_layout
    ctrl = ReflexController(params, env_id, env_kwargs)
    obs, _ = env.reset(seed=int(reset_seed), options={"phase": phase})
    ctrl.reset(env)
    p = u.physics
    ix, iz = p.coordinates.index("pelvis_tx"), p.coordinates.index("pelvis_tz")
    iy = p.coordinates.index("pelvis_rotation") if "pelvis_rotation" in p.free_coordinates else None
    act, torso = L["muscle_activation"].slice, L.index("body_pos_rot", "torso.z")
    ipr, ipl = L.index("body_pos_rot", "calcn_r.z"), L.index("body_pos_rot", "calcn_l.z")
    fr, fl = L.index("foot_r_force", "y"), L.index("foot_l_force", "y")
    q0 = p.coordinate_values()
    x, z, lean, eff, gr, gl, pr, pl = [q0[ix]], [q0[iz]], [], [], [], [], [], []
    yaw = [q0[iy]] if iy is not None else []
    spheres = p.contact_spheres
    groups = {f"{k}_{s}": np.array([n.startswith(f"{s}_{k}") for n in spheres]) for s in "rl" for k in ("heel", "toe")}
    loads: list[FloatArray] = []
    jnames = [f"{j}_{s}" for j in GAIT_JOINTS for s in "rl"]
    jidx = [L.index("joint_pos", n) for n in jnames]
    joints: list[NDArray[np.float32]] = []
    terminated = truncated = unstable = False
    noise = (excitation_noise(noise_sd, noise_seed, phase, steps, int(env.action_space.shape[0]), reset_seed)
             if noise_sd > 0 else None)
    k = 0
    while not (terminated or truncated):
        u_exc = ctrl.act(obs)
        if noise is not None:
            u_exc = np.clip(u_exc + noise[k], 0.0, 1.0).astype(np.float32)
        k += 1
        obs, _, terminated, truncated, info = env.step(u_exc)
        unstable = bool(info.get("sim_unstable", False))
        if unstable:
            break
        q = p.coordinate_values()
        x.append(q[ix])
        z.append(q[iz])
        if iy is not None:
            yaw.append(q[iy])
        a = obs[act].astype(np.float64)
        eff.append(float(a @ a))
        lean.append(-float(obs[torso]))
        loads.append(p.sphere_loads())
        gr.append(float(obs[fr]))
        gl.append(float(obs[fl]))
        pr.append(float(obs[ipr]))
        pl.append(float(obs[ipl]))
        joints.append(obs[jidx])
    jarr = np.asarray(joints, dtype=np.float64).reshape(-1, len(jnames))
    larr = np.asarray(loads, dtype=np.float64).reshape(-1, len(spheres))
    return EpisodeRecord(float(u.dt), steps * float(u.dt), bool(terminated), np.asarray(x), np.asarray(lean),
                         np.asarray(eff), np.asarray(gr), np.asarray(gl), unstable,
                         {n: jarr[:, k] for k, n in enumerate(jnames)}, np.asarray(z), np.asarray(yaw),
                         {g: (larr[:, sel].sum(axis=1) if len(larr) else np.zeros(0)) for g, sel in groups.items()},
                         {"r": np.asarray(pr), "l": np.asarray(pl)})


def generation_phases(cfg: OptimizeConfig, generation: int) -> tuple[float, ...]:
    """The start phases (cycle fractions in [0, 1)) of generation ``generation`` (0-based): ``cfg.phases``, each
    moved by U(-phase_jitter, phase_jitter) from a generator seeded by ``(seed, generation)`` when the jitter
    is > 0. Pure: a resumed run draws the same starts."""
    if cfg.phase_jitter <= 0:
        return cfg.phases
    rng = np.random.default_rng([cfg.seed, generation])
    moved = np.mod(np.asarray(cfg.phases) + rng.uniform(-cfg.phase_jitter, cfg.phase_jitter, len(cfg.phases)), 1.0)
    return tuple(float(p) for p in moved)


def generation_reset_seeds(cfg: OptimizeConfig, generation: int) -> tuple[int, ...]:
    """The env reset seed of each start of generation ``generation`` (0-based), one per ``cfg.phases``: all 0 when
    ``reset_noise`` is 0 (the seed then draws nothing), else integers in [0, 2^31) from a generator seeded by
    ``(seed, generation, 1)``. Pure: a resumed run draws the same starts."""
    if cfg.reset_noise <= 0:
        return (0,) * len(cfg.phases)
    rng = np.random.default_rng([cfg.seed, generation, 1])
    return tuple(int(v) for v in rng.integers(0, 2**31, len(cfg.phases)))


def evaluate_candidate(x: Sequence[float], cfg: OptimizeConfig,
                       phases: Sequence[float] | None = None,
                       reset_seeds: Sequence[int] | None = None) -> list[EpisodeResult]:
    """Every start of one candidate (multipliers ``x``): ``phases`` (default ``cfg.phases``), each reset with its
    entry of ``reset_seeds`` (default 0 for every start)."""
    params = ReflexParams(cfg.dimension, np.asarray(x, dtype=np.float64), cfg.env_id, cfg.env_kwargs, cfg.speed)
    ref = reference_cycles() if cfg.gait_weight > 0 else None
    starts = cfg.phases if phases is None else phases
    seeds = (0,) * len(starts) if reset_seeds is None else tuple(reset_seeds)
    if len(seeds) != len(starts):
        raise ValueError(f"{len(starts)} start phases but {len(seeds)} reset seeds")
    kw = cfg.episode_env_kwargs
    return [episode_cost(run_episode(params, cfg.env_id, kw, cfg.episode_s, ph, cfg.start_noise(i, len(starts)),
                                     cfg.seed, rs), cfg, ph, ref, rs)
            for i, (ph, rs) in enumerate(zip(starts, seeds))]


def _evaluate_job(job: tuple[list[float], dict[str, Any], list[float], list[int] | None]) -> list[EpisodeResult]:
    x, cfg, phases, seeds = job
    return evaluate_candidate(x, OptimizeConfig.from_dict(cfg), phases, seeds)


# -- parallel evaluation -------------------------------------------------------------------------------------
class Evaluator:
    """Maps candidates to their episode results: in process, on a process pool, or on Ray."""

    def __init__(self, cfg: OptimizeConfig) -> None:
        self.cfg = cfg
        self._pool: Any = None
        self._ray: Any = None
        if cfg.ray_address is not None:
            try:
                import ray
            except ImportError as exc:
                raise ValueError("--ray-address needs Ray: pip install 'musclewalk[ray]'") from exc
            if not ray.is_initialized():
                ray.init(address=cfg.ray_address)
            self._ray = (ray, ray.remote(_evaluate_job))
        elif cfg.workers > 1:
            import multiprocessing as mp

            self._pool = mp.get_context("spawn").Pool(cfg.workers)

    def map(self, xs: Sequence[Sequence[float]], phases: Sequence[float] | None = None,
            reset_seeds: Sequence[int] | None = None) -> list[list[EpisodeResult]]:
        """Each candidate's episodes from ``phases`` (default: the config's), reset with ``reset_seeds``
        (default: 0 each)."""
        cfg = self.cfg.to_dict()
        starts = [float(p) for p in (self.cfg.phases if phases is None else phases)]
        seeds = None if reset_seeds is None else [int(s) for s in reset_seeds]
        jobs = [([float(v) for v in x], cfg, starts, seeds) for x in xs]
        if self._ray is not None:
            ray, remote = self._ray
            return list(ray.get([remote.remote(j) for j in jobs]))
        if self._pool is not None:
            return list(self._pool.map(_evaluate_job, jobs, chunksize=1))
        return [_evaluate_job(j) for j in jobs]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool.join()
            self._pool = None

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


# -- the run ---------------------------------------------------------------------------------------------
@dataclass
class RunState:
    """What state.pkl holds (everything a resume needs)."""

    es: Any
    rng_state: Any
    generation: int = 0
    episodes: int = 0
    wall_s: float = 0.0
    best_x: list[float] | None = None
    best_cost: float = math.inf
    best_results: list[EpisodeResult] = field(default_factory=list)
    log: list[dict[str, float]] = field(default_factory=list)
    #: How many generations' starts ``best_cost`` averages (moving starts re-evaluate the best).
    best_evaluations: int = 0
    #: The generation (1-based) that found the best (0: not recorded, states written before it was).
    best_generation: int = 0


@dataclass(frozen=True)
class OptimizeResult:
    run_dir: Path
    generation: int
    episodes: int
    wall_s: float
    best_cost: float
    best: ReflexParams
    best_results: list[EpisodeResult]


def start_point(cfg: OptimizeConfig) -> FloatArray:
    """Initial multipliers: nominal, or ``init_params`` extended to the run's dimension."""
    if cfg.init_params is None:
        return P.nominal(cfg.dimension)
    return P.extend(ReflexParams.load(cfg.init_params), cfg.dimension)


def _new_state(cfg: OptimizeConfig) -> RunState:
    import cma

    lo, hi = P.bounds(cfg.dimension)
    x0 = np.clip(start_point(cfg), lo, hi)
    stds = None
    if cfg.dimension == 3 and cfg.frontal_sigma is not None:
        stds = np.ones(len(x0))
        stds[len(P.SAGITTAL):] = cfg.frontal_sigma / cfg.sigma0
    np.random.seed(cfg.seed)  # cma samples from numpy's global RNG (its own "seed" option treats 0 as "time")
    opts = {"popsize": cfg.popsize, "seed": np.nan, "bounds": [list(lo), list(hi)], "verbose": -9,
            "CMA_stds": None if stds is None else list(stds), "maxiter": 10**9, "tolfun": 0, "tolx": 0,
            "tolfunhist": 0, "tolstagnation": 10**9}
    es = cma.CMAEvolutionStrategy(list(x0), cfg.sigma0, opts)
    return RunState(es=es, rng_state=np.random.get_state())


def _thaw(blob: bytes) -> RunState:
    """A :class:`RunState` from its pickle, with numpy's global RNG restored to its saved state."""
    st: RunState = pickle.loads(blob)
    _restore_rng(st)
    return st


def _restore_rng(st: RunState) -> None:
    """CMA-ES samples from numpy's global RNG; pickling its bound ``randn`` made a private copy: point it back at
    the global one and restore that one's state."""
    st.es.opts["randn"] = np.random.randn
    np.random.set_state(st.rng_state)


_STATE_EXPECTED = "a pickled RunState (CMA-ES object, numpy RNG state, best so far, log) as control optimize writes it"


def read_state(path: Path, cfg: OptimizeConfig) -> RunState:
    """``RUN/state.pkl`` of a run of ``cfg``, checked, then thawed as :func:`_thaw` does: a truncated or foreign
    pickle, another object, or a CMA-ES state of another size than ``cfg``'s controller is a ValueError naming
    the file and the field."""
    try:
        st = pickle.loads(path.read_bytes())
    except Exception as exc:  # an unpickler meeting a damaged file raises almost anything
        raise ValueError(f"{path}: not a readable CMA-ES state (expected {_STATE_EXPECTED}): "
                         f"{type(exc).__name__}: {exc}") from exc
    if not isinstance(st, RunState):
        raise ValueError(f"{path}: holds a {type(st).__name__}, expected {_STATE_EXPECTED}")
    n = len(P.names(cfg.dimension))
    if not (callable(getattr(st.es, "ask", None)) and callable(getattr(st.es, "tell", None))
            and getattr(st.es, "N", None) == n):
        raise ValueError(f"{path}: field 'es' is not a CMA-ES state of the {n} parameters of a {cfg.dimension}-D "
                         f"controller (got {type(st.es).__name__} of {getattr(st.es, 'N', '?')})")
    for name in ("generation", "episodes"):
        v = getattr(st, name)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ValueError(f"{path}: field {name!r} is {v!r}, expected an integer >= 0")
    if st.best_x is not None and (len(st.best_x) != n or not np.all(np.isfinite(np.asarray(st.best_x, float)))):
        raise ValueError(f"{path}: field 'best_x' holds {len(st.best_x)} values, expected {n} finite multipliers "
                         f"of a {cfg.dimension}-D controller")
    if not isinstance(st.log, list) or not isinstance(st.best_results, list):
        raise ValueError(f"{path}: fields 'log' and 'best_results' must be lists")
    try:
        _restore_rng(st)
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise ValueError(f"{path}: field 'rng_state' is not a numpy RNG state: {exc}") from exc
    return st


def _check_resume(cfg: OptimizeConfig, run_dir: Path) -> None:
    saved = read_json_object(run_dir / CONFIG_FILE)
    now = cfg.to_dict()
    defaults = {f.name: f.default for f in dataclasses.fields(OptimizeConfig)}
    diff = [k for k in now if k not in RESUMABLE and saved.get(k, defaults.get(k)) != now[k]]
    if diff:
        d = ", ".join(f"{k}: {saved.get(k)!r} -> {now[k]!r}" for k in diff)
        raise ValueError(f"{run_dir / CONFIG_FILE}: a resumed run must keep its config (only {', '.join(RESUMABLE)} "
                         f"may change); differs: {d}")


def _write_log(path: Path, log: list[dict[str, float]]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(LOG_COLUMNS), lineterminator="\n")
    w.writeheader()
    for row in log:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    atomic_write_text(path, buf.getvalue())


def read_log(path: str | os.PathLike[str]) -> list[dict[str, float]]:
    """A run's log.csv as rows of floats."""
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def plot_curve(log: Sequence[dict[str, float]], path: str | os.PathLike[str], title: str = "") -> Path:
    """Learning curve PNG: wall minutes vs best cost, best survival (s) and best speed (m/s)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = [r["wall_min"] for r in log]
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.4))
    ax[0].plot(m, [r["best_cost"] for r in log], label="best")
    ax[0].plot(m, [r["gen_median_cost"] for r in log], alpha=0.5, label="generation median")
    ax[0].set(xlabel="wall time (min)", ylabel="cost", yscale="log")
    ax[0].legend()
    ax[1].plot(m, [r["best_duration_s"] for r in log])
    ax[1].set(xlabel="wall time (min)", ylabel="best candidate: mean survival (s)")
    ax[2].plot(m, [r["best_speed"] for r in log])
    ax[2].set(xlabel="wall time (min)", ylabel="best candidate: mean speed (m/s)")
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _best_params(cfg: OptimizeConfig, st: RunState, command: str | None) -> ReflexParams:
    res = st.best_results
    found = st.best_generation or next((int(r["generation"]) for r in st.log if r["best_cost"] == st.best_cost),
                                       st.generation)
    prov = {"optimizer": "CMA-ES (cma)", "command": command, "seed": cfg.seed, "generation": st.generation,
            "best_generation": found,
            "episodes": st.episodes, "wall_min": round(st.wall_s / 60, 3), "cost": st.best_cost,
            "cost_evaluations": st.best_evaluations,
            "starts": [dataclasses.asdict(r) for r in res], "config": cfg.to_dict()}
    return ReflexParams(cfg.dimension, np.asarray(st.best_x), cfg.env_id, cfg.env_kwargs, cfg.speed, prov)


def optimize(cfg: OptimizeConfig, run_dir: str | os.PathLike[str], *, command: str | None = None,
             stop_after: int | None = None, on_generation: Callable[[RunState], None] | None = None) -> OptimizeResult:
    """Run (or resume) CMA-ES in ``run_dir`` until ``cfg.generations`` / ``cfg.max_minutes``.

    ``stop_after``: return after this many generations of this call (tests simulate a kill with it).
    """
    from tqdm.auto import tqdm

    run = Path(run_dir)
    state_path = run / STATE_FILE
    if state_path.is_file():
        _check_resume(cfg, run)
        st = read_state(state_path, cfg)
    else:
        if (run / CONFIG_FILE).exists():
            _check_resume(cfg, run)
        run.mkdir(parents=True, exist_ok=True)
        st = _new_state(cfg)
    saved_cfg = {k: v for k, v in cfg.to_dict().items()}
    atomic_write_json(run / CONFIG_FILE, saved_cfg)
    done = 0
    bar = tqdm(total=cfg.generations, initial=st.generation, disable=not cfg.progress, desc="cma-es", unit="gen",
               file=sys.stderr)
    try:
        with Evaluator(cfg) as ev:
            while st.generation < cfg.generations:
                if cfg.max_minutes is not None and st.wall_s >= 60 * cfg.max_minutes:
                    break
                if stop_after is not None and done >= stop_after:
                    break
                t0 = time.perf_counter()
                xs = st.es.ask()
                phases = generation_phases(cfg, st.generation)
                seeds = generation_reset_seeds(cfg, st.generation)
                again = cfg.robust_starts and st.best_x is not None  # re-evaluate the best on these starts
                results = ev.map(list(xs) + ([st.best_x] if again else []), phases, seeds)
                st.episodes += sum(len(rs) for rs in results)
                if again:
                    rs = results.pop()
                    n = st.best_evaluations
                    st.best_cost = (st.best_cost * n + float(np.mean([r.cost for r in rs]))) / (n + 1)
                    st.best_evaluations, st.best_results = n + 1, rs
                costs = [float(np.mean([r.cost for r in rs])) for rs in results]
                st.es.tell(xs, costs)
                k = int(np.argmin(costs))
                if costs[k] < st.best_cost:
                    st.best_cost, st.best_x, st.best_results = costs[k], [float(v) for v in xs[k]], results[k]
                    st.best_evaluations, st.best_generation = 1, st.generation + 1
                st.generation += 1
                st.wall_s += time.perf_counter() - t0
                mean = lambda rs, a: float(np.mean([getattr(r, a) for r in rs]))  # noqa: E731
                row = {"generation": st.generation, "episodes": st.episodes, "wall_min": st.wall_s / 60,
                       "best_cost": st.best_cost, "best_duration_s": mean(st.best_results, "duration"),
                       "best_speed": mean(st.best_results, "speed"), "gen_best_cost": costs[k],
                       "gen_best_duration_s": mean(results[k], "duration"), "gen_best_speed": mean(results[k], "speed"),
                       "gen_median_cost": float(np.median(costs)), "sigma": float(st.es.sigma)}
                st.log.append(row)
                st.rng_state = np.random.get_state()
                blob = pickle.dumps(st)
                atomic_write_bytes(state_path, blob)
                # go on from the checkpoint itself, exactly as a resumed run would (a CMA-ES object restored
                # from a pickle does not sample quite like the live one: it then injects its pending
                # two-point step-size directions)
                st = _thaw(blob)
                _write_log(run / LOG_FILE, st.log)
                _best_params(cfg, st, command).save(run / BEST_FILE)
                if st.generation % 10 == 0:
                    plot_curve(st.log, run / CURVE_FILE, f"{cfg.env_id} at {cfg.speed} m/s")
                bar.update(1)
                bar.set_postfix(best=f"{st.best_cost:.2f}", t=f"{row['best_duration_s']:.1f}s",
                                v=f"{row['best_speed']:.2f}")
                done += 1
                if on_generation is not None:
                    on_generation(st)
    finally:
        bar.close()
    if st.log:
        plot_curve(st.log, run / CURVE_FILE, f"{cfg.env_id} at {cfg.speed} m/s")
    if st.best_x is None:
        raise ValueError(f"{run}: no generation evaluated (generations {cfg.generations} already done?)")
    return OptimizeResult(run, st.generation, st.episodes, st.wall_s, st.best_cost, _best_params(cfg, st, command),
                          st.best_results)


def command_line(argv: Sequence[str] | None = None) -> str:
    """The command as typed (``musclewalk control optimize ...``) for provenance."""
    args = list(sys.argv[1:] if argv is None else argv)
    return "musclewalk " + " ".join(shlex.quote(a) for a in args)
