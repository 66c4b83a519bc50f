"""Compute the OpenSim 4.6 reference data for the muscle-force checks (issue: muscles that behave like OpenSim's).

Run once, with OpenSim's Python package (``pip install opensim``; not a musclewalk dependency), from the
repository root::

    python tests/data/make_opensim_reference.py

It writes, next to this script (the tests read only these CSVs, never OpenSim):

- ``gait14dof22musc_isometric.csv``: per right-leg muscle, isometric (``equilibrateMuscles``: fibre velocity 0)
  tendon force, fibre length, pennation angle, musculotendon length and moment arm, with every muscle at
  activation 1 and at the minimum (0.01), on a grid of one coordinate at a time (hip flexion, hip adduction,
  knee, ankle; 5 deg steps over each coordinate's full range of motion), the other coordinates at 0.
  Joint moments are ``sum(tendon_force * moment_arm)`` over the muscles.
- ``gait14dof22musc_activation_step.csv``: every coordinate locked at 0; muscles equilibrated at activation
  0.01, then excitation 1 from t = 0 to 0.2 s and 0 after (a 10 microsecond ramp), simulated with OpenSim's
  Manager (accuracy 1e-8) and sampled every 1 ms to 0.5 s: activation, tendon force and fibre length per
  right-leg muscle.
- ``gait14dof22musc_moment_arms_2d.csv``: musculotendon length and moment arms about both coordinates of the
  bi-articular muscles on two-coordinate grids (hamstrings and rect_fem: hip flexion x knee; gastroc: knee x
  ankle) over the full ranges of motion, 10 deg steps.

And, as package data (``musclewalk/model/data/``; v2's knee path correction, :mod:`musclewalk.model.paths`):

- ``gait14dof22musc_knee_paths.csv``: musculotendon length and knee moment arm of every muscle crossing a knee
  (hamstrings, bifemsh, rect_fem, vasti, gastroc; both sides) on a 1 deg grid of that knee's full range of
  motion (-120..10 deg), the other coordinates at 0.
- ``gait14dof22musc_hip_paths.csv``: the same for iliopsoas (its moving path point follows hip flexion) over hip
  flexion's full range (-120..120 deg, 1 deg grid): v4's path correction, whose model has no path movers.

Units: m, N, rad, s.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import opensim as osim

HERE = Path(__file__).resolve().parent
OSIM = HERE.parent.parent / "assets" / "musculoskeletal" / "source" / "gait14dof22musc_20170320.osim"
RIGHT = ("abd_r", "add_r", "hamstrings_r", "bifemsh_r", "glut_max_r", "iliopsoas_r", "rect_fem_r", "vasti_r",
         "gastroc_r", "soleus_r", "tib_ant_r")
#: Full ranges of motion (deg) swept one coordinate at a time.
GRID_DEG = {"hip_flexion_r": (-30, 90), "hip_adduction_r": (-30, 20), "knee_angle_r": (-120, 10),
            "ankle_angle_r": (-40, 20)}
ACTIVATIONS = (1.0, 0.01)
PAIRS_2D = {"hamstrings_r": ("hip_flexion_r", "knee_angle_r"), "rect_fem_r": ("hip_flexion_r", "knee_angle_r"),
            "gastroc_r": ("knee_angle_r", "ankle_angle_r")}
STEP_OFF, STEP_END, STEP_DT = 0.2, 0.5, 0.001
KNEE_MUSCLES = ("hamstrings", "bifemsh", "rect_fem", "vasti", "gastroc")
PACKAGE_DATA = HERE.parent.parent / "musclewalk" / "model" / "data"


def _write(path: Path, header: list[str], rows: list[list]) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{v:.8g}" if isinstance(v, float) else v for v in r])
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)
    print(f"wrote {path.name}: {len(rows)} rows")


def _model() -> tuple[osim.Model, osim.State]:
    model = osim.Model(str(OSIM))
    state = model.initSystem()
    return model, state


def _zero_pose(model: osim.Model, state: osim.State) -> None:
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        if not c.getLocked(state) and c.getName() != "pelvis_ty":
            c.setValue(state, 0.0, False)


def isometric() -> None:
    model, state = _model()
    muscles = {n: osim.Thelen2003Muscle.safeDownCast(model.getMuscles().get(n)) for n in RIGHT}
    cs = model.getCoordinateSet()
    rows = []
    for coord, (lo, hi) in GRID_DEG.items():
        c = cs.get(coord)
        for deg in range(lo, hi + 1, 5):
            for act in ACTIVATIONS:
                _zero_pose(model, state)
                c.setValue(state, math.radians(deg), False)
                model.realizePosition(state)
                for m in model.getMuscles():
                    osim.Thelen2003Muscle.safeDownCast(m).setActivation(state, act)
                model.equilibrateMuscles(state)
                model.realizeDynamics(state)
                for n, m in muscles.items():
                    rows.append([coord, math.radians(deg), act, n, m.getLength(state), m.getTendonForce(state),
                                 m.getFiberLength(state), m.getPennationAngle(state),
                                 m.computeMomentArm(state, c)])
    _write(HERE / "gait14dof22musc_isometric.csv",
           ["coordinate", "coordinate_value_rad", "activation", "muscle", "mtu_length_m", "tendon_force_N",
            "fiber_length_m", "pennation_angle_rad", "moment_arm_m"], rows)


def activation_step() -> None:
    model = osim.Model(str(OSIM))
    ctrl = osim.PrescribedController()
    ctrl.setName("step")
    for m in model.getMuscles():
        ctrl.addActuator(m)
        f = osim.PiecewiseLinearFunction()
        for t, u in ((0.0, 1.0), (STEP_OFF, 1.0), (STEP_OFF + 1e-5, 0.0), (STEP_END + 1.0, 0.0)):
            f.addPoint(t, u)
        ctrl.prescribeControlForActuator(m.getName(), f)
    model.addController(ctrl)
    state = model.initSystem()
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        if c.getName() != "pelvis_ty":
            c.setValue(state, 0.0, False)
        c.setLocked(state, True)
    for m in model.getMuscles():
        osim.Thelen2003Muscle.safeDownCast(m).setActivation(state, 0.01)
    model.equilibrateMuscles(state)
    muscles = {n: osim.Thelen2003Muscle.safeDownCast(model.getMuscles().get(n)) for n in RIGHT}
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-8)
    manager.initialize(state)
    rows = []
    for k in range(int(round(STEP_END / STEP_DT)) + 1):
        t = k * STEP_DT
        if k > 0:
            state = manager.integrate(t)
        model.realizeDynamics(state)
        for n, m in muscles.items():
            rows.append([t, n, m.getActivation(state), m.getTendonForce(state), m.getFiberLength(state)])
    _write(HERE / "gait14dof22musc_activation_step.csv",
           ["time_s", "muscle", "activation", "tendon_force_N", "fiber_length_m"], rows)


def moment_arms_2d() -> None:
    model, state = _model()
    cs = model.getCoordinateSet()
    rows = []
    for mus, (ca, cb) in PAIRS_2D.items():
        m = model.getMuscles().get(mus)
        ra, rb = (GRID_DEG[ca], GRID_DEG[cb])
        for da in np.arange(ra[0], ra[1] + 1e-9, 10.0):
            for db in np.arange(rb[0], rb[1] + 1e-9, 10.0):
                _zero_pose(model, state)
                cs.get(ca).setValue(state, math.radians(da), False)
                cs.get(cb).setValue(state, math.radians(db), False)
                model.realizePosition(state)
                rows.append([mus, ca, math.radians(da), cb, math.radians(db), m.getLength(state),
                             m.computeMomentArm(state, cs.get(ca)), m.computeMomentArm(state, cs.get(cb))])
    _write(HERE / "gait14dof22musc_moment_arms_2d.csv",
           ["muscle", "coordinate_a", "value_a_rad", "coordinate_b", "value_b_rad", "mtu_length_m",
            "moment_arm_a_m", "moment_arm_b_m"], rows)


def _path_table(coordinate: str, muscles: tuple[str, ...], degrees: range, name: str) -> None:
    """Musculotendon length and moment arm about ``coordinate`` (``{side}`` filled with r and l) of each of
    ``muscles`` (``<muscle>_<side>``) on the 1-deg grid ``degrees``, the other coordinates at 0, to the package
    data file ``name``."""
    model, state = _model()
    cs = model.getCoordinateSet()
    rows = []
    for side in ("r", "l"):
        coord = cs.get(coordinate.format(side=side))
        for deg in degrees:
            _zero_pose(model, state)
            coord.setValue(state, math.radians(deg), False)
            model.realizePosition(state)
            for mus in muscles:
                m = model.getMuscles().get(f"{mus}_{side}")
                rows.append([f"{mus}_{side}", coord.getName(), math.radians(deg), m.getLength(state),
                             m.computeMomentArm(state, coord)])
    PACKAGE_DATA.mkdir(exist_ok=True)
    _write(PACKAGE_DATA / name, ["muscle", "coordinate", "coordinate_value_rad", "mtu_length_m", "moment_arm_m"], rows)


def knee_paths() -> None:
    _path_table("knee_angle_{side}", KNEE_MUSCLES, range(-120, 11), "gait14dof22musc_knee_paths.csv")


def hip_paths() -> None:
    _path_table("hip_flexion_{side}", ("iliopsoas",), range(-120, 121), "gait14dof22musc_hip_paths.csv")


if __name__ == "__main__":
    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()  # no opensim.log left behind
    isometric()
    knee_paths()
    hip_paths()
    moment_arms_2d()
    activation_step()
