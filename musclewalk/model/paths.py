"""v2's knee path correction: OpenSim's musculotendon lengths and knee moment arms for the muscles crossing a knee.

Why. MuJoCo's spatial tendons cannot follow OpenSim's knee exactly: its joint couplings are polynomials of degree
4 at most, so the tibia turns about a fitted fixed pivot and the quadriceps' moving path points ride on fitted
circles, and a tendon cannot drop a path point where OpenSim's ConditionalPathPoint switches off. The knee moment
arms are off by 3-9 mm (the quadriceps beyond 85 deg of flexion, the hamstrings and bifemsh in deep flexion),
which for the vasti (F0 = 9,594 N) is up to 23 % of the knee's isometric moment.

What. OpenSim 4.6 itself tabulates, on a 1 deg grid of each knee's full range (-120..10 deg, the other
coordinates at 0), the musculotendon length and knee moment arm of every muscle crossing it
(``data/gait14dof22musc_knee_paths.csv``, from ``tests/data/make_opensim_reference.py``). :class:`KneePaths`
evaluates the built model's own tendon length and knee moment arm on the same grid and keeps the differences
``dl(q) = l_osim(q) - l_model(q)`` and ``dr(q) = r_osim(q) - r_model(q)``. :class:`~musclewalk.model.stepping.
ThelenStepper` adds them, interpolated linearly at the current knee angle: the fibre solve sees
``l_MT + dl``, and the knee receives the tendon force times ``dr`` besides MuJoCo's own moment. The
differences depend on the knee angle only, which holds exactly for the single-joint muscles (vasti, bifemsh) and
to 0.2-0.5 mm for the bi-articular ones over OpenSim's hip x knee and knee x ankle grids (they were 3-4 mm).

Units: m, rad.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: OpenSim's knee path table for gait14dof22musc (3-D and planar models share their legs).
KNEE_PATHS_CSV = Path(__file__).resolve().parent / "data" / "gait14dof22musc_knee_paths.csv"


def read_knee_paths(path: str | Path = KNEE_PATHS_CSV) -> dict[str, tuple[str, FloatArray, FloatArray, FloatArray]]:
    """``{muscle: (coordinate, q (rad, increasing, uniform), length (m), moment arm (m))}`` from a table.

    Raises:
        ValueError: the file is empty, a muscle has fewer than two points, or its grid is not uniform and
            increasing (naming the file and the muscle).
    """
    rows: dict[str, list[tuple[str, float, float, float]]] = defaultdict(list)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows[r["muscle"]].append((r["coordinate"], float(r["coordinate_value_rad"]), float(r["mtu_length_m"]),
                                      float(r["moment_arm_m"])))
    if not rows:
        raise ValueError(f"{path}: no rows")
    out = {}
    for mus, pts in rows.items():
        q = np.array([p[1] for p in pts])
        step = np.diff(q)
        if len(q) < 2 or np.any(step <= 0) or np.ptp(step) > 1e-4 * abs(step[0]):
            raise ValueError(f"{path}: muscle {mus!r}: coordinate values must be a uniform increasing grid")
        out[mus] = (pts[0][0], q, np.array([p[2] for p in pts]), np.array([p[3] for p in pts]))
    return out


class KneePaths:
    """The knee path correction of a built gait14dof22musc model (module docstring).

    Args:
        model: a model built by :mod:`musclewalk.model.build` (read, not changed).
        path: OpenSim's table (default: :data:`KNEE_PATHS_CSV`).

    Attributes:
        actuators: shape ``(k,)``, the corrected actuators' ids (those of the table's muscles in ``model``).
        qpos_adr, dof_adr: shape ``(k,)``, the knee joint's qpos and dof address of each.
        grid: shape ``(3, k)``: first knee angle (rad), grid step (rad), number of points.
        dl, dr: shape ``(k, n)``: the length (m) and moment-arm (m) differences on the grid.
    """

    def __init__(self, model: mujoco.MjModel, path: str | Path = KNEE_PATHS_CSV) -> None:
        from musclewalk.model.kinematics import mtu_length_and_moment_arm, set_coordinates

        table = read_knee_paths(path)
        data = mujoco.MjData(model)
        ids, qadr, dadr, grids, dls, drs = [], [], [], [], [], []
        for mus, (coord, q, length, arm) in table.items():
            a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, mus)
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, coord)
            if a < 0 or j < 0:
                continue
            ours = []
            for v in q:
                mujoco.mj_resetData(model, data)
                set_coordinates(model, data, {coord: float(v)})
                ours.append(mtu_length_and_moment_arm(model, data, mus, coord))
            ol, oa = np.array(ours).T
            ids.append(a)
            qadr.append(int(model.jnt_qposadr[j]))
            dadr.append(int(model.jnt_dofadr[j]))
            grids.append((q[0], (q[-1] - q[0]) / (len(q) - 1), len(q)))
            dls.append(length - ol)
            drs.append(arm - oa)
        n = max((len(x) for x in dls), default=0)
        self.actuators = np.array(ids, dtype=np.intp)
        self.qpos_adr = np.array(qadr, dtype=np.intp)
        self.dof_adr = np.array(dadr, dtype=np.intp)
        self.grid = np.array(grids, dtype=np.float64).T.reshape(3, len(ids))
        self.dl = np.zeros((len(ids), n))
        self.dr = np.zeros((len(ids), n))
        for k, (x, y) in enumerate(zip(dls, drs)):
            self.dl[k, : len(x)] = x
            self.dr[k, : len(y)] = y

    def at(self, k: int, q: float) -> tuple[float, float]:
        """``(dl, dr)`` (m) of the ``k``-th corrected actuator at knee angle ``q`` (rad; clamped to the grid)."""
        q0, step, n = self.grid[:, k]
        x = np.arange(int(n)) * step + q0
        return float(np.interp(q, x, self.dl[k, : int(n)])), float(np.interp(q, x, self.dr[k, : int(n)]))
