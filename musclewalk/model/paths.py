"""Path corrections: OpenSim's musculotendon lengths and moment arms, tabulated per muscle and coordinate.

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

Physics versions. v2 (``"thelen"``) corrects the knee muscles of the full model, whose moving and conditional
path points ride on coupled "mover" joints. Its stepper applied the moment correction with the wrong sign
(``F_T (r - dr)`` instead of ``F_T (r + dr)``, see :func:`musclewalk.model.thelen.prepare`); that is kept so v2
and v3 runs reproduce. v4 (``"thelen_v4"``) applies it with OpenSim's sign, and drops the movers altogether
(:func:`remove_path_movers`: 10 joints and their 10 equality constraints, nv 24 -> 14 in 3-D), every moving
point fixed where its coordinate is 0: the tables (:data:`V4_PATH_TABLES`: the knee's, and iliopsoas over hip
flexion, ``data/gait14dof22musc_hip_paths.csv``) then carry the whole difference to OpenSim along each muscle's
coordinate.

Units: m, rad.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: OpenSim's knee path table for gait14dof22musc (3-D and planar models share their legs).
KNEE_PATHS_CSV = Path(__file__).resolve().parent / "data" / "gait14dof22musc_knee_paths.csv"
#: OpenSim's hip path table: iliopsoas (the one muscle with a moving point off the knee) over hip flexion.
HIP_PATHS_CSV = Path(__file__).resolve().parent / "data" / "gait14dof22musc_hip_paths.csv"
#: The tables of physics v4, whose model has no path movers (:func:`remove_path_movers`).
V4_PATH_TABLES: tuple[Path, ...] = (KNEE_PATHS_CSV, HIP_PATHS_CSV)
#: The path tables of each Thelen physics version (:class:`~musclewalk.model.stepping.ThelenStepper`'s ``version``).
PATH_TABLES: dict[int, tuple[Path, ...]] = {2: (KNEE_PATHS_CSV,), 4: V4_PATH_TABLES}
#: Bodies lighter than this (kg) are the builder's massless carriers of moving path points.
MOVER_MASS_MAX = 1e-4


def remove_path_movers(spec: mujoco.MjSpec) -> int:
    """Drop the path movers of a built gait14dof22musc spec, in place: every joint that is not an OpenSim
    coordinate and sits on a massless body (the builder's carriers of moving and retracting path points), the
    equality constraints coupling them, and the keyframes (their qpos no longer fits). Each moving site stays
    where it is at its body's rest pose (its coordinate at 0).

    Returns:
        the number of joints removed (10 in gait14dof22musc, 3-D and planar alike).

    Raises:
        ValueError: the spec was not built by musclewalk (no OpenSim coordinate list).
    """
    text = next((t for t in spec.texts if t.name == "opensim_coordinates"), None)
    if text is None:
        raise ValueError("the spec has no 'opensim_coordinates' text: was it built by musclewalk?")
    coordinates = set(text.data.split(","))
    movers = {j.name for j in spec.joints
              if j.name not in coordinates and j.type != mujoco.mjtJoint.mjJNT_FREE and j.parent.mass <= MOVER_MASS_MAX}
    for e in list(spec.equalities):
        if e.name1 in movers or e.name2 in movers:
            spec.delete(e)
    for j in list(spec.joints):
        if j.name in movers:
            spec.delete(j)
    for k in list(spec.keys):
        spec.delete(k)
    return len(movers)


def read_knee_paths(path: str | Path = KNEE_PATHS_CSV) -> dict[str, tuple[str, FloatArray, FloatArray, FloatArray]]:
    """``{muscle: (coordinate, q (rad, increasing, uniform), length (m), moment arm (m))}`` from a table (one
    coordinate per muscle; the knee's and the hip's tables have the same columns).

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
    """The path correction of a built gait14dof22musc model (module docstring): the knee muscles' by default.

    Args:
        model: a model built by :mod:`musclewalk.model.build` (read, not changed).
        path: OpenSim's table (default: :data:`KNEE_PATHS_CSV`), or several (:data:`V4_PATH_TABLES`).

    Raises:
        ValueError: a muscle is in two of the tables.

    Attributes:
        actuators: shape ``(k,)``, the corrected actuators' ids (those of the table's muscles in ``model``).
        qpos_adr, dof_adr: shape ``(k,)``, the qpos and dof address of each one's coordinate (its knee, or the
            hip flexion for iliopsoas).
        grid: shape ``(3, k)``: first coordinate value (rad), grid step (rad), number of points.
        dl, dr: shape ``(k, n)``: the length (m) and moment-arm (m) differences on the grid.
    """

    def __init__(self, model: mujoco.MjModel, path: str | Path | Sequence[str | Path] = KNEE_PATHS_CSV) -> None:
        from musclewalk.model.kinematics import mtu_length_and_moment_arm, set_coordinates

        table: dict[str, tuple[str, FloatArray, FloatArray, FloatArray]] = {}
        for p in ((path,) if isinstance(path, (str, Path)) else tuple(path)):
            part = read_knee_paths(p)
            twice = sorted(set(part) & set(table))
            if twice:
                raise ValueError(f"{p}: muscles {twice} are already in another path table")
            table.update(part)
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
        """``(dl, dr)`` (m) of the ``k``-th corrected actuator at coordinate value ``q`` (rad; clamped to the
        grid)."""
        q0, step, n = self.grid[:, k]
        x = np.arange(int(n)) * step + q0
        return float(np.interp(q, x, self.dl[k, : int(n)])), float(np.interp(q, x, self.dr[k, : int(n)]))
