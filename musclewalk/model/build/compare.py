"""Compare a rebuilt MJCF with the committed one.

The builder is deterministic except for one step: the least-squares fit of MuJoCo's muscle curves to each
Thelen2003 muscle (:func:`musclewalk.model.muscle.fit_mujoco_muscle`). Its objective is flat along some
directions of the 9 parameters, so floating-point differences between machines (CPU instruction sets, BLAS
builds) move the fitted ``gainprm`` / ``biasprm`` by up to a few 1e-3 in the shape parameters while the force
curves they give stay the same. Only v0 / v1 physics (MuJoCo's own muscles) read these curves; v2 and later
compute forces from the ``opensim_thelen_*`` parameters, which are copied, not fitted.

:func:`mjcf_differences` therefore asks for every line to be identical, except that a muscle actuator's
``gainprm`` / ``biasprm`` may differ where the isometric and moving force at full activation, evaluated with
MuJoCo's ``mju_muscleGain`` / ``mju_muscleBias`` over the actuator's length range and +/- 0.5 m/s, stays within
``force_tol`` of its maximum isometric force.
"""

from __future__ import annotations

import re

import mujoco
import numpy as np

FITTED_ATTRIBUTES = ("gainprm", "biasprm")
#: How far a rebuilt file's fitted muscle forces may move from the committed file's: a fraction of each muscle's
#: max isometric force (the fit moves by up to 0.33 % between the machines measured)
FITTED_FORCE_TOL = 0.01
_ATTRIBUTE = re.compile(r'(\w+)="([^"]*)"')


def _floats(text: str) -> np.ndarray:
    return np.array([float(t) for t in text.split()], dtype=np.float64)


def muscle_force_grid(gainprm: np.ndarray, biasprm: np.ndarray, lengthrange: np.ndarray,
                      n_lengths: int = 41, velocities: np.ndarray | None = None) -> np.ndarray:
    """Actuator force at activation 1 (N, MuJoCo's sign: negative pulls), shape ``(n_lengths, n_velocities)``.

    ``lengthrange`` (m, shape (2,)) is the actuator's; lengths span it, velocities (m/s) default to
    -0.5..0.5 in 11 steps.
    """
    vel = np.linspace(-0.5, 0.5, 11) if velocities is None else np.asarray(velocities, dtype=np.float64)
    out = np.empty((n_lengths, vel.size))
    for i, length in enumerate(np.linspace(lengthrange[0], lengthrange[1], n_lengths)):
        bias = mujoco.mju_muscleBias(float(length), lengthrange, 0.0, biasprm)
        for j, v in enumerate(vel):
            out[i, j] = mujoco.mju_muscleGain(float(length), float(v), lengthrange, 0.0, gainprm) + bias
    return out


def _actuator_difference(expected: str, actual: str) -> float | None:
    """Largest force difference over max isometric force (fraction), or None if more than the fitted
    attributes differ or the line is not a muscle actuator."""
    ea, aa = dict(_ATTRIBUTE.findall(expected)), dict(_ATTRIBUTE.findall(actual))
    if not expected.lstrip().startswith("<general") or ea.get("gaintype") != "muscle":
        return None
    if {k: v for k, v in ea.items() if k not in FITTED_ATTRIBUTES} != \
            {k: v for k, v in aa.items() if k not in FITTED_ATTRIBUTES}:
        return None
    lengthrange = _floats(ea["lengthrange"])
    grids = [muscle_force_grid(_floats(d["gainprm"]), _floats(d["biasprm"]), lengthrange) for d in (ea, aa)]
    fmax = max(abs(float(_floats(ea["gainprm"])[2])), 1e-12)
    return float(np.max(np.abs(grids[0] - grids[1]))) / fmax


def mjcf_differences(expected: str, actual: str, force_tol: float = FITTED_FORCE_TOL) -> list[str]:
    """What differs between two MJCF texts beyond the fitted muscle curves' tolerance; empty if equivalent.

    ``force_tol`` is a fraction of each muscle's max isometric force (default :data:`FITTED_FORCE_TOL`). Each
    entry names the line number (1-based) and, for an actuator, its name and the force difference.
    """
    e_lines, a_lines = expected.splitlines(), actual.splitlines()
    if len(e_lines) != len(a_lines):
        return [f"line count {len(e_lines)} != {len(a_lines)}"]
    problems = []
    for n, (e, a) in enumerate(zip(e_lines, a_lines), start=1):
        if e == a:
            continue
        diff = _actuator_difference(e, a)
        name = dict(_ATTRIBUTE.findall(e)).get("name", "?")
        if diff is None:
            problems.append(f"line {n}: {e.strip()[:80]!r} != {a.strip()[:80]!r}")
        elif diff > force_tol:
            problems.append(f"line {n}: actuator {name}: force differs by {100 * diff:.2f} % of max isometric "
                            f"force (tolerance {100 * force_tol:.2f} %)")
    return problems
