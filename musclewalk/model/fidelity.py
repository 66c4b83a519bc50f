"""Muscle-force fidelity against OpenSim 4.6: isometric joint moments, tendon forces, the activation step response.

The reference tables are computed by OpenSim itself (``tests/data/make_opensim_reference.py``; the CSVs
``gait14dof22musc_isometric.csv`` and ``gait14dof22musc_activation_step.csv`` next to it). This module compares
a built model stepped by :class:`~musclewalk.model.stepping.ThelenStepper` with them; ``tests/model`` asserts the
figures and ``benchmarks/check_muscles.py`` prints them. Units: N, N m, m, rad, s.

The joint moments are the ones the stepper applies (:func:`applied_moment`: the muscles' generalised force on the
coordinate, through the couplings), not tendon force times a moment arm computed on the side: the two agree
only where the stepper applies the path correction as the path predicts (v4; v2's knee differs, see
:mod:`musclewalk.model.paths`).
"""

from __future__ import annotations

import csv
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.model import thelen as T
from musclewalk.model.assets import load_spec
from musclewalk.model.kinematics import apply_couplings, mtu_length_and_moment_arm, set_coordinates
from musclewalk.model.paths import KneePaths
from musclewalk.model.stepping import THELEN_VERSIONS, ThelenStepper, physics_spec

FloatArray = NDArray[np.float64]

#: The walking range (deg) of each swept coordinate, where the moment targets apply.
WALKING_RANGE_DEG = {"hip_flexion_r": (-30.0, 60.0), "knee_angle_r": (-90.0, 0.0), "ankle_angle_r": (-30.0, 20.0),
                     "hip_adduction_r": (-20.0, 15.0)}


#: The physics versions with Thelen muscles these checks run on.
THELEN_PHYSICS = tuple(THELEN_VERSIONS)


def _check_thelen(physics: str) -> None:
    if physics not in THELEN_PHYSICS:
        raise ValueError(f"the fidelity checks need a Thelen physics {THELEN_PHYSICS}, got {physics!r}")


def physics_model(physics: str = "thelen", name: str = "gait14dof22musc") -> mujoco.MjModel:
    """A fresh model for the checks of ``physics`` (:data:`THELEN_PHYSICS`): the committed one with the
    physics' edits (:func:`~musclewalk.model.stepping.physics_spec`).

    Raises:
        ValueError: a physics without Thelen muscles.
    """
    _check_thelen(physics)
    return physics_spec(physics, load_spec(name)).compile()


def _thelen_stepper(model: mujoco.MjModel, data: mujoco.MjData, physics: str) -> ThelenStepper:
    _check_thelen(physics)
    return ThelenStepper(model, data, version=THELEN_VERSIONS[physics])


def applied_moment(model: mujoco.MjModel, data: mujoco.MjData, coordinate: str, step: float = 1e-6) -> float:
    """The muscles' generalised force on ``coordinate`` (N m) as the stepper applies it, at rest after
    :meth:`~musclewalk.model.stepping.HillStepper.forward`: ``(M^T f + qfrc_applied) . dq``, with ``M`` MuJoCo's
    actuator moments, ``f`` the actuator forces, ``qfrc_applied`` the stepper's path correction (its damping
    compensation is 0 at rest) and ``dq`` the motion of every dof per unit of the coordinate through the
    couplings (the path movers follow it). ``data`` is not changed."""
    j = int(model.joint(coordinate).id)
    d2 = mujoco.MjData(model)
    d2.qpos[:] = data.qpos
    d2.qpos[model.jnt_qposadr[j]] += step
    apply_couplings(model, d2)
    dq = np.zeros(model.nv)
    mujoco.mj_differentiatePos(model, dq, step, data.qpos, d2.qpos)
    M = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(M, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind)
    return float((M.T @ data.actuator_force + data.qfrc_applied) @ dq)


def path_length_and_moment_arm(model: mujoco.MjModel, data: mujoco.MjData, muscle: str, coordinate: str,
                               paths: KneePaths | None) -> tuple[float, float]:
    """Musculotendon length (m) and moment arm (m) about ``coordinate`` at ``data``'s pose, as v2 sees them:
    MuJoCo's tendon plus the knee path correction ``paths`` where it applies (None: MuJoCo's alone)."""
    length, arm = mtu_length_and_moment_arm(model, data, muscle, coordinate)
    if paths is not None:
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, muscle)
        hit = np.flatnonzero(paths.actuators == a)
        if hit.size:
            k = int(hit[0])
            dl, dr = paths.at(k, float(data.qpos[paths.qpos_adr[k]]))
            length += dl
            if int(model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, coordinate)]) == \
                    paths.dof_adr[k]:
                arm += dr
    return length, arm


@dataclass(frozen=True)
class IsometricPoint:
    """One pose of the isometric grid: the swept coordinate's value (rad), the activation of every muscle, and
    per right-leg muscle (same order in each array, ``muscles``) OpenSim's and our tendon force (N), moment arm
    (m) and musculotendon length (m); ``opensim_moment`` and ``path_moment`` sum force x moment arm over them (N m),
    ``moment`` is the moment the stepper applies (:func:`applied_moment`, N m)."""

    coordinate: str
    value: float
    activation: float
    muscles: tuple[str, ...]
    opensim_force: FloatArray
    force: FloatArray
    max_isometric_force: FloatArray
    opensim_arm: FloatArray
    arm: FloatArray
    opensim_length: FloatArray
    length: FloatArray
    moment: float

    @property
    def opensim_moment(self) -> float:
        return float(np.dot(self.opensim_force, self.opensim_arm))

    @property
    def path_moment(self) -> float:
        """Our tendon forces times our corrected moment arms: the moment the paths predict."""
        return float(np.dot(self.force, self.arm))


def read_isometric(path: str | Path) -> dict[tuple[str, float, float], list[dict[str, str]]]:
    """OpenSim's isometric table grouped by (coordinate, value rad, activation)."""
    groups: dict[tuple[str, float, float], list[dict[str, str]]] = defaultdict(list)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            key = (r["coordinate"], round(float(r["coordinate_value_rad"]), 8), float(r["activation"]))
            groups[key].append(r)
    if not groups:
        raise ValueError(f"{path}: no rows")
    return groups


def isometric_points(model: mujoco.MjModel, path: str | Path, physics: str = "thelen") -> list[IsometricPoint]:
    """Our static equilibrium (:meth:`ThelenStepper.forward`) at every pose and activation of OpenSim's
    isometric table ``path``, under ``physics`` (:data:`THELEN_PHYSICS`). ``model`` is converted in place (a
    fresh one: :func:`physics_model`)."""
    data = mujoco.MjData(model)
    stepper = _thelen_stepper(model, data, physics)
    names = [model.actuator(i).name for i in range(model.nu)]
    out = []
    for (coord, value, act), rows in read_isometric(path).items():
        mujoco.mj_resetData(model, data)
        set_coordinates(model, data, {coord: value})
        data.act[:] = act
        stepper.forward()
        mus = tuple(r["muscle"] for r in rows)
        idx = [names.index(m) for m in mus]
        arms, lengths = [], []
        for m in mus:
            length_m, arm_m = path_length_and_moment_arm(model, data, m, coord, stepper.knee_paths)
            arms.append(arm_m)
            lengths.append(length_m)
        force, arm, length = (np.array([float(r[k]) for r in rows]) for k in
                              ("tendon_force_N", "moment_arm_m", "mtu_length_m"))
        out.append(IsometricPoint(coord, value, act, mus, force, stepper.fiber[T.FB_TENDON, idx].copy(),
                                  stepper.thelen[idx, T.TP_F0].copy(), arm, np.array(arms), length, np.array(lengths),
                                  applied_moment(model, data, coord)))
    return out


@dataclass(frozen=True)
class MomentSummary:
    """Isometric moment errors of one coordinate and activation over its walking range."""

    coordinate: str
    activation: float
    n: int
    worst_relative: float  # max |M - M_osim| / |M_osim| where |M_osim| >= 20 N m (nan if none)
    worst_absolute: float  # N m
    worst_force: float     # max |F - F_osim| / F0 over the muscles and poses
    peak_opensim: float    # N m, the largest |M_osim|


def summarise(points: list[IsometricPoint], walking: dict[str, tuple[float, float]] = WALKING_RANGE_DEG,
              min_moment: float = 20.0) -> list[MomentSummary]:
    """Per (coordinate, activation): the worst moment and force errors over the walking range."""
    groups: dict[tuple[str, float], list[IsometricPoint]] = defaultdict(list)
    for p in points:
        lo, hi = walking[p.coordinate]
        if np.radians(lo) - 1e-9 <= p.value <= np.radians(hi) + 1e-9:
            groups[(p.coordinate, p.activation)].append(p)
    out = []
    for (coord, act), ps in sorted(groups.items()):
        rel = [abs(p.moment - p.opensim_moment) / abs(p.opensim_moment) for p in ps
               if abs(p.opensim_moment) >= min_moment]
        out.append(MomentSummary(coord, act, len(ps), max(rel) if rel else float("nan"),
                                 max(abs(p.moment - p.opensim_moment) for p in ps),
                                 max(float(np.max(np.abs(p.force - p.opensim_force) / p.max_isometric_force))
                                     for p in ps),
                                 max(abs(p.opensim_moment) for p in ps)))
    return out


@dataclass(frozen=True)
class StepResponse:
    """An excitation step (1 from t = 0 to ``off``, then 0), coordinates locked, against OpenSim."""

    muscle: str
    activation_rmse: float      # over the sampled steps
    force_rmse: float           # N
    max_isometric_force: float  # N
    t50_on: float               # s, ours: activation halfway from its start to 1 (linear between samples)
    t50_on_opensim: float
    t50_off: float              # s after ``off``: halfway back down
    t50_off_opensim: float


def _crossing(t: NDArray[np.floating], a: FloatArray, level: float, rising: bool) -> float:
    k = int(np.flatnonzero(a >= level if rising else a <= level)[0])
    return float(t[k - 1] + (level - a[k - 1]) / (a[k] - a[k - 1]) * (t[k] - t[k - 1]))


def step_response(model: mujoco.MjModel, path: str | Path, h: float | None = None,
                  off: float = 0.2, physics: str = "thelen") -> list[StepResponse]:
    """Our activation and tendon force after an excitation step with the coordinates locked at 0, against
    OpenSim's table ``path`` (``gait14dof22musc_activation_step.csv``). With the coordinates locked the
    stepper's per-muscle work is exactly :func:`~musclewalk.model.thelen.activation_step` and
    :func:`~musclewalk.model.thelen.solve_fiber` at a constant musculotendon length, which is what this runs
    (at the model's timestep unless ``h`` is given)."""
    data = mujoco.MjData(model)
    stepper = _thelen_stepper(model, data, physics)
    h = float(model.opt.timestep) if h is None else h
    mujoco.mj_resetData(model, data)
    set_coordinates(model, data, {})
    data.act[:] = 0.01
    stepper.forward()
    names = [model.actuator(i).name for i in range(model.nu)]
    ref: dict[str, list[tuple[float, float, float]]] = defaultdict(list)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            ref[r["muscle"]].append((float(r["time_s"]), float(r["activation"]), float(r["tendon_force_N"])))
    out = []
    for mus, rows in ref.items():
        i = names.index(mus)
        p = stepper.thelen[i]
        tr, ar, fr = (np.array(c) for c in zip(*rows))
        lmt = float(data.actuator_length[i])
        n = int(round(tr[-1] / h))
        t = np.arange(n + 1) * h
        acts, forces = np.zeros(n + 1), np.zeros(n + 1)
        a = float(data.act[i])
        length = float(stepper.fiber[T.FB_LENGTH, i])
        for k in range(n + 1):
            if k > 0:
                length, ft = T.solve_fiber(lmt, a, length, h, p, length)[:2]
            else:
                ft = float(stepper.fiber[T.FB_TENDON, i])
            acts[k], forces[k] = a, ft
            a = T.activation_step(a, 1.0 if t[k] < off - 1e-9 else 0.0, h, p[T.TP_TAU_A], p[T.TP_TAU_D],
                                  p[T.TP_AMIN])
        a_ref, f_ref = np.interp(t, tr, ar), np.interp(t, tr, fr)
        mid_on = 0.5 * (ar[0] + 1.0)
        on, on_r = t < off, tr < off
        mid_off = 0.5 * (1.0 + ar[0])
        out.append(StepResponse(
            mus, float(np.sqrt(np.mean((acts - a_ref) ** 2))), float(np.sqrt(np.mean((forces - f_ref) ** 2))),
            float(p[T.TP_F0]), _crossing(t[on], acts[on], mid_on, True), _crossing(tr[on_r], ar[on_r], mid_on, True),
            _crossing(t[~on], acts[~on], mid_off, False) - off, _crossing(tr[~on_r], ar[~on_r], mid_off, False) - off))
    return out


@dataclass(frozen=True)
class GeometryError:
    """RMSE (m) of a muscle's musculotendon length and moment arm(s) against OpenSim's over a grid."""

    muscle: str
    coordinates: tuple[str, ...]
    n: int
    length_rmse: float
    moment_arm_rmse: tuple[float, ...]


def moment_arms_2d(model: mujoco.MjModel, path: str | Path, paths: KneePaths | None = None) -> list[GeometryError]:
    """Bi-articular muscles on OpenSim's two-coordinate grids (``gait14dof22musc_moment_arms_2d.csv``): length
    and both moment arms against OpenSim's, the other coordinates at 0, with the knee path correction ``paths``
    (v2's geometry) or without (None: MuJoCo's tendons, v0/v1). ``model`` is not converted."""
    data = mujoco.MjData(model)
    errs: dict[tuple[str, str, str], list[tuple[float, float, float]]] = defaultdict(list)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            ca, cb = r["coordinate_a"], r["coordinate_b"]
            mujoco.mj_resetData(model, data)
            set_coordinates(model, data, {ca: float(r["value_a_rad"]), cb: float(r["value_b_rad"])})
            length, arm_a = path_length_and_moment_arm(model, data, r["muscle"], ca, paths)
            _, arm_b = path_length_and_moment_arm(model, data, r["muscle"], cb, paths)
            errs[(r["muscle"], ca, cb)].append((length - float(r["mtu_length_m"]), arm_a - float(r["moment_arm_a_m"]),
                                               arm_b - float(r["moment_arm_b_m"])))
    out = []
    for (mus, ca, cb), e in errs.items():
        rms = np.sqrt(np.mean(np.square(e), axis=0))
        out.append(GeometryError(mus, (ca, cb), len(e), float(rms[0]), (float(rms[1]), float(rms[2]))))
    return out


def moment_arms_1d(model: mujoco.MjModel, path: str | Path, ranges_deg: dict[str, tuple[float, float]],
                   paths: KneePaths | None = None) -> list[GeometryError]:
    """Every muscle-coordinate pair of OpenSim's one-coordinate sweeps (``gait14dof22musc_mtu_curves.csv``)
    within ``ranges_deg`` (coordinate name without its side suffix -> (min, max) deg), with or without the knee
    path correction ``paths`` (see :func:`moment_arms_2d`)."""
    data = mujoco.MjData(model)
    errs: dict[tuple[str, str], list[tuple[float, float]]] = defaultdict(list)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            coord, q = r["coordinate"], float(r["coordinate_value_rad"])
            lo, hi = ranges_deg[coord[:-2]]
            if not np.radians(lo) - 1e-9 <= q <= np.radians(hi) + 1e-9:
                continue
            mujoco.mj_resetData(model, data)
            set_coordinates(model, data, {coord: q})
            length, arm = path_length_and_moment_arm(model, data, r["muscle"], coord, paths)
            errs[(r["muscle"], coord)].append((length - float(r["mtu_length_m"]), arm - float(r["moment_arm_m"])))
    out = []
    for (mus, coord), e in errs.items():
        rms = np.sqrt(np.mean(np.square(e), axis=0))
        out.append(GeometryError(mus, (coord,), len(e), float(rms[0]), (float(rms[1]),)))
    return out
