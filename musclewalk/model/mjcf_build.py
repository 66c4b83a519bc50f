"""Build an MJCF model (via ``mujoco.MjSpec``) from a parsed OpenSim model.

The world keeps OpenSim's frame: y is up, gravity is (0, -9.80665, 0), x points forward. Every OpenSim body
becomes a MuJoCo body whose frame is the OpenSim body frame, so positions, path points and inertias carry
over unchanged. How each OpenSim feature is represented (see also ``assets/musculoskeletal/README.md``):

* CustomJoint: slide joints for the translation axes first (OpenSim expresses them in the parent frame),
  then hinge joints for the rotation axes in order (body-fixed sequence, as OpenSim composes them). Joints
  are named after their OpenSim coordinate. Locked coordinates get no joint: their value is folded into the
  body frame (a leading rotation) or must be zero. Unclamped coordinates are unlimited, as in OpenSim.
* Translations that are functions of the joint's only free rotation (the knee's SimmSplines) are folded into
  the hinge: it turns about a fixed pivot fitted to them (``coupled_translations="pivot"``, no extra degree
  of freedom; :func:`fit_pivot`). Otherwise (``"slides"``) each becomes a slide joint named
  ``<coordinate>_<axis name>`` coupled to the coordinate by a joint equality (quartic fit of the spline).
* A MovingPathPoint becomes a massless child body (named after the point) carrying a site. If it moves in a
  plane with one coordinate (``moving_points="hinge"``), the body turns about a hinge ``<point>_angle`` at
  the centre of the circle fitted to the path, the angle coupled to the coordinate; otherwise slide joints
  coupled the same way move it. On a pivoted body the path is fitted through the pivot approximation (where
  the OpenSim point lies relative to the parent), so the error of the pivot does not reach these points.
  The joints get armature so the coupling stays well conditioned (hinges ``armature * radius^2``, the same
  effective mass at the site); the inertia this adds to the knee is ``armature * (d site / dq)^2``, up to
  about 3e-3 kg m^2 per point near full extension.
* A ConditionalPathPoint becomes a moving site too (``conditional_points="retract"``): coupled to its
  coordinate, it sits on the OpenSim point where the condition holds and retracts onto the straight line
  between its neighbours where it does not, so it stops bending the path, as the dropped point does in
  OpenSim. The retraction is fitted at the default pose of the other coordinates. Where the straight line
  runs past the point's far neighbour (the retracted site would have to sit on the neighbour itself), a
  fixed site (``"always"``) or no site (``"never"``) reproduces OpenSim better; ``conditional_points="auto"``
  (the default) scores the three against OpenSim's switching path over the coordinate's range and takes the
  best for each point. ``"retract"``, ``"always"``, ``"never"`` and ``"default_pose"`` (a fixed site if the
  condition holds at the default pose) force one rule for all points.
* Thelen2003Muscle: a MuJoCo muscle actuator on a spatial tendon through the path sites, with activation
  dynamics from the file and force curves fitted by :func:`musclewalk.model.muscle.fit_mujoco_muscle`.
* ContactSphere / ContactHalfSpace + HuntCrossleyForce: sphere geoms against a plane, friction from the file,
  soft-contact parameters from :class:`BuildOptions`.
* CoordinateLimitForce: a fixed tendon on the coordinate with a dead-band spring (zero inside the limits,
  the file's stiffness beyond them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk import __version__
from musclewalk.model.functions import Constant, Function, LinearFunction
from musclewalk.model.muscle import fit_mujoco_muscle
from musclewalk.model.osim import (
    ConditionalPathPoint,
    ContactHalfSpace,
    ContactSphere,
    Coordinate,
    Joint,
    MovingPathPoint,
    OsimModel,
    read_osim,
)

FloatArray = NDArray[np.float64]

#: OpenSim muscle parameters stored per muscle as ``<numeric name="opensim_muscle_NAME">`` (N, m, m, rad,
#: optimal fibre lengths per s), for read-outs of fibre length, velocity and force from the rigid tendon.
MUSCLE_PARAMETERS = ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                     "pennation_angle_at_optimal", "max_contraction_velocity")
MUSCLE_PARAMETERS_PREFIX = "opensim_muscle_"
#: Thelen2003Muscle's curve and activation parameters stored per muscle as ``<numeric name="opensim_thelen_NAME">``
#: (s, s, then dimensionless strains, shape factors and ratios, rad), for the elastic-tendon physics
#: (:mod:`musclewalk.model.thelen`).
THELEN_PARAMETERS = ("activation_time_constant", "deactivation_time_constant", "FmaxTendonStrain",
                     "FmaxMuscleStrain", "KshapeActive", "KshapePassive", "Af", "Flen", "fv_linear_extrap_threshold",
                     "minimum_activation", "maximum_pennation_angle")
THELEN_PARAMETERS_PREFIX = "opensim_thelen_"


def integrator_enum(name: str) -> mujoco.mjtIntegrator:
    """MuJoCo's integrator by its MJCF name (``euler``, ``rk4``, ``implicit``, ``implicitfast``, ``discrete``
    where the installed MuJoCo has it)."""
    members = {k.removeprefix("mjINT_").lower(): v for k, v in mujoco.mjtIntegrator.__members__.items()}
    if name not in members:
        raise ValueError(f"unknown integrator {name!r}; this MuJoCo ({mujoco.__version__}) has {sorted(members)}")
    return members[name]


class BuildError(ValueError):
    """The OpenSim model uses a feature the MJCF builder cannot represent."""


@dataclass(frozen=True)
class BuildOptions:
    """Simulation and representation choices. Times in s, masses in kg."""

    timestep: float = 0.005
    integrator: str = "implicitfast"
    solver_iterations: int = 50
    #: warm-starting Newton from the previous step's accelerations does not pay here (measured: ~7 % slower)
    warmstart: bool = False
    contact_solref: tuple[float, float] = (0.01, 1.0)
    contact_solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    #: direct stiffness and damping (negative solref, 1/s^2 and 1/s): twice as stiff as the stiffest
    #: time-constant form (0.01 s, refsafe at timestep 0.005); stable while k dt^2 < 4 - 2 b dt
    coupling_solref: tuple[float, float] = (-40000.0, -250.0)
    coupling_solimp: tuple[float, float, float, float, float] = (0.9999, 0.9999, 0.001, 0.5, 2.0)
    coupling_degree: int = 4
    #: coordinate-driven translations of a one-hinge joint (the knee): "pivot" moves the hinge axis to a
    #: fitted fixed point (no extra degree of freedom), "slides" couples a slide per axis to the coordinate
    coupled_translations: str = "pivot"
    #: MovingPathPoints that move in a plane: "hinge" carries the site on a circle fitted to its path (one
    #: coupled hinge), "slides" moves it with one coupled slide per moving axis
    moving_points: str = "hinge"
    #: where each pivot is fitted (coordinate-name prefix, min deg, max deg)
    pivot_range_deg: tuple[tuple[str, float, float], ...] = (("knee_angle", -90.0, 0.0),)
    mover_armature: float = 1.0
    #: armature (kg m^2) per coordinate-name prefix. The ankle's coordinate-limit spring (20 N m/deg = 1146
    #: N m/rad, an explicit passive force) on the foot's 0.0148 kg m^2 about the ankle axis is at the edge of
    #: explicit stability at the 0.005 s step: under bang-bang excitations 3.5 % of episodes blew up; 0.002
    #: kg m^2 (+13 % of that inertia) gives 0 of 200.
    coordinate_armature: tuple[tuple[str, float], ...] = (("ankle_angle", 0.002),)
    mover_mass: float = 1e-6
    conditional_points: str = "auto"
    #: physiological range of motion (coordinate-name prefix, min deg, max deg) over which the conditional
    #: point representations are scored; other coordinates use their CoordinateLimitForce limits.
    range_of_motion_deg: tuple[tuple[str, float, float], ...] = (
        ("hip_flexion", -30.0, 90.0), ("knee_angle", -120.0, 10.0), ("ankle_angle", -40.0, 20.0),
        ("hip_adduction", -30.0, 20.0))
    visuals: bool = True


# ------------------------------------------------------------------------------------------- helpers


def _sig(x: float, digits: int = 10) -> float:
    """Round to ``digits`` significant digits so that rebuilt files are byte-identical across machines."""
    if x == 0 or not math.isfinite(x):
        return float(x)
    return float(f"{x:.{digits}g}")


def _sigv(v: object, digits: int = 10) -> list[float]:
    return [_sig(float(x), digits) for x in np.ravel(v)]  # type: ignore[arg-type]


def _axis_angle_quat(axis: FloatArray, angle: float) -> FloatArray:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, dtype=float), angle)
    return q


def _quat_mul(a: FloatArray, b: FloatArray) -> FloatArray:
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, a, b)
    return q


def euler_xyz_body_fixed_quat(angles: tuple[float, float, float]) -> FloatArray:
    """Quaternion (w, x, y, z) of OpenSim's XYZ body-fixed Euler angles (rad)."""
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for axis, ang in zip(np.eye(3), angles):
        q = _quat_mul(q, _axis_angle_quat(axis, ang))
    return q


def _quat_rotate(q: FloatArray, v: FloatArray) -> FloatArray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, dtype=float), q)
    return out


def _is_identity_linear(fn: Function) -> bool:
    return isinstance(fn, LinearFunction) and fn.slope == 1.0 and fn.intercept == 0.0


def _is_constant_over(fn: Function, lo: float, hi: float) -> bool:
    if isinstance(fn, Constant):
        return True
    q = np.linspace(lo, hi, 201)
    vals = fn(q)
    return bool(np.ptp(vals) < 1e-12)


def fit_coupling(fn: Function, q0: float, lo: float, hi: float, degree: int) -> tuple[FloatArray, float]:
    """Fit ``fn(q) - fn(q0) ~ sum_k a_k (q - q0)^k`` (k = 1..degree) over [lo, hi].

    Returns (polycoef, max_abs_error) with polycoef = (a0=0, a1, ..., a4) as MuJoCo's joint equality wants
    (``y1 - y1_0 = poly(y2 - y2_0)``); the error is in the unit of ``fn`` (m).
    """
    if not 1 <= degree <= 4:
        raise ValueError("MuJoCo joint couplings are polynomials of degree 1..4")
    q = np.linspace(lo, hi, 400)
    dq = q - q0
    target = fn(q) - float(fn(q0))
    basis = np.stack([dq**k for k in range(1, degree + 1)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
    coef = np.array(_sigv(coef))
    err = float(np.max(np.abs(basis @ coef - target)))
    poly = np.zeros(5)
    poly[1 : degree + 1] = coef
    return poly, err


def _rotation(axis: FloatArray, angle: float) -> FloatArray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, _axis_angle_quat(np.asarray(axis, dtype=float), angle))
    return mat.reshape(3, 3)


def fit_pivot(translations: list[tuple[FloatArray, Function]], axis: FloatArray, lo: float,
              hi: float) -> tuple[FloatArray, float]:
    """Fold coordinate-driven translations of a hinge's body into a fixed pivot of the hinge.

    ``translations`` are (axis in the body frame, function of the hinge angle q); the hinge rotates by q
    about ``axis`` (body frame). Finds the pivot j (body frame, perpendicular to ``axis``) for which
    ``(I - R(q)) j`` best matches ``t(q) - t(0)`` in least squares over [lo, hi]; returns (j, max error in m
    over [lo, hi]).
    """
    qs = np.linspace(lo, hi, 261)
    t = np.array([sum(np.asarray(a) * (float(fn(q)) - float(fn(0.0))) for a, fn in translations) for q in qs])
    basis = np.concatenate([np.eye(3) - _rotation(axis, q) for q in qs])
    j, *_ = np.linalg.lstsq(basis, t.ravel(), rcond=None)
    j = np.array(_sigv(j))
    err = np.linalg.norm((basis @ j).reshape(-1, 3) - t, axis=1)
    return j, float(err.max())


def _corrected(fn: Function, residual: Function, i: int) -> Function:
    """``fn`` plus component ``i`` of ``residual`` (vectorised over q)."""
    def out(q: object) -> object:
        qa = np.asarray(q, dtype=float)
        extra = np.array([residual(float(x))[i] for x in np.ravel(qa)]).reshape(qa.shape)
        return np.asarray(fn(qa)) + extra
    return out  # type: ignore[return-value]


def fit_circle(points: FloatArray) -> tuple[FloatArray, float]:
    """Least-squares circle (centre, radius) through 2-D ``points`` (algebraic fit, then Gauss-Newton)."""
    x, y = points[:, 0], points[:, 1]
    a = np.stack([2 * x, 2 * y, np.ones_like(x)], axis=1)
    (cx, cy, k), *_ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)
    c = np.array([cx, cy])
    for _ in range(20):
        d = points - c
        rho = np.linalg.norm(d, axis=1)
        jac = np.concatenate([-d / rho[:, None], -np.ones((len(rho), 1))], axis=1)
        res = rho - rho.mean()
        step, *_ = np.linalg.lstsq(jac, -res, rcond=None)
        c = c + step[:2]
    return np.array(_sigv(c)), float(np.linalg.norm(points - c, axis=1).mean())


def _pivot_residual(translations: list[tuple[FloatArray, Function]], axis: FloatArray,
                    pivot: FloatArray) -> Function:
    """q -> R(q)^T (t(q) - t(0) - (I - R(q)) pivot): the OpenSim body origin's offset from the pivoted one,
    in the body frame (shape (3,) for a scalar q)."""

    def residual(q: float) -> FloatArray:
        rot = _rotation(axis, q)
        t = sum(np.asarray(a) * (float(fn(q)) - float(fn(0.0))) for a, fn in translations)
        return rot.T @ (t - (np.eye(3) - rot) @ pivot)

    return residual  # type: ignore[return-value]


@dataclass
class _Coupling:
    slide: str
    coordinate: str
    polycoef: FloatArray


# -------------------------------------------------------------------------------------------- builder


class _Builder:
    def __init__(self, model: OsimModel, options: BuildOptions,
                 decisions: dict[str, str] | None = None) -> None:
        self.m = model
        self.o = options
        self.decisions = dict(decisions or {})
        self.spec = mujoco.MjSpec()
        self.bodies: dict[str, mujoco.MjsBody] = {}
        self.couplings: list[_Coupling] = []
        self.coords: dict[str, Coordinate] = {c.name: c for c in model.coordinates}
        self.locked: dict[str, float] = {}
        self.retractors: list[tuple[ConditionalPathPoint, str, str]] = []
        self.scores: dict[str, dict[str, float]] = {}
        self.pivot_errors: dict[str, float] = {}
        self.mover_sites: dict[str, list[float]] = {}
        #: body -> (coordinate, q -> where a point fixed in the OpenSim body frame lies in the built body
        #: frame, minus its location): the moving points of a pivoted body are fitted through this
        self.pivot_residuals: dict[str, tuple[str, Function]] = {}

    # -- world --------------------------------------------------------------------------------------
    def world(self) -> None:
        s = self.spec
        s.modelname = self.m.name
        s.compiler.degree = False
        s.compiler.autolimits = True
        s.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        s.option.timestep = self.o.timestep
        s.option.gravity = list(self.m.gravity)
        s.option.integrator = integrator_enum(self.o.integrator)
        s.option.iterations = self.o.solver_iterations
        if not self.o.warmstart:
            s.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_WARMSTART
        s.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
        s.visual.global_.elevation = -15
        s.visual.global_.azimuth = 90
        s.stat.center = [0.0, 0.9, 0.0]
        s.stat.extent = 1.8
        self.bodies["ground"] = s.worldbody
        s.worldbody.add_light(name="sun", pos=[0, 6, 4], dir=[0, -1, -0.6], diffuse=[0.8, 0.8, 0.8])
        s.worldbody.add_camera(name="side", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                               pos=[0.3, 1.0, 3.2], xyaxes=[1, 0, 0, 0, 1, 0])
        s.worldbody.add_camera(name="front", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                               pos=[3.2, 1.0, 0.0], xyaxes=[0, 0, -1, 0, 1, 0])
        tex = s.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                            builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                            rgb1=[0.25, 0.3, 0.35], rgb2=[0.35, 0.4, 0.45])
        mat = s.add_material(name="grid", texrepeat=[8, 8], reflectance=0.1)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
        s.add_material(name="bone", rgba=[0.9, 0.86, 0.75, 1.0])
        s.add_material(name="contact", rgba=[0.2, 0.5, 0.9, 0.6])

    # -- bodies and joints ----------------------------------------------------------------------------
    def body(self, joint: Joint) -> None:
        b = self.m.body(joint.child_body)
        if any(joint.location) or any(joint.orientation):
            raise BuildError(f"joint {joint.name!r}: a joint frame offset in the child body is not supported")
        parent = self.bodies.get(joint.parent_body)
        if parent is None:
            raise BuildError(f"joint {joint.name!r}: parent {joint.parent_body!r} not built yet")
        q_f = euler_xyz_body_fixed_quat(joint.orientation_in_parent)
        pos = np.asarray(joint.location_in_parent, dtype=float)
        trans = [a for a in joint.spatial_transform if not a.is_rotation]
        rots = [a for a in joint.spatial_transform if a.is_rotation]

        # rotations: fold leading locked/constant ones into the body frame, hinge the free ones
        q_fold = np.array([1.0, 0.0, 0.0, 0.0])
        hinges: list[tuple[str, FloatArray, Coordinate]] = []
        for ax in rots:
            axis = np.asarray(ax.axis, dtype=float)
            if not ax.coordinates:
                val = float(ax.function(0.0))
                if val == 0.0:
                    continue
                if hinges:
                    raise BuildError(f"joint {joint.name!r}: constant rotation after a free one")
                q_fold = _quat_mul(q_fold, _axis_angle_quat(axis, val))
                continue
            coord = self.coords[ax.coordinates[0]]
            if coord.locked:
                val = float(ax.function(coord.default_value))
                self.locked[coord.name] = coord.default_value
                if val == 0.0:
                    continue
                if hinges:
                    raise BuildError(f"joint {joint.name!r}: locked coordinate {coord.name!r} at a non-zero "
                                     "value after a free rotation cannot be folded")
                q_fold = _quat_mul(q_fold, _axis_angle_quat(axis, val))
                continue
            if not _is_identity_linear(ax.function):
                raise BuildError(f"joint {joint.name!r}: rotation {ax.name} must be the coordinate itself")
            hinges.append((coord.name, axis, coord))

        body = parent.add_body(name=b.name)
        body.quat = _sigv(_quat_mul(q_f, q_fold))
        if b.mass > 0:
            body.mass = b.mass
            body.ipos = list(b.mass_center)
            body.fullinertia = list(b.inertia)
            body.explicitinertial = True
        elif hinges or trans:
            raise BuildError(f"body {b.name!r} moves but has no mass")
        self.bodies[b.name] = body

        # translations: in the joint frame F, i.e. in the body frame before the folded rotation
        def in_body(v: FloatArray) -> FloatArray:
            inv = np.array([q_fold[0], -q_fold[1], -q_fold[2], -q_fold[3]])
            return _quat_rotate(inv, v)

        offset = np.zeros(3)
        slides: list[tuple[str, FloatArray, float]] = []
        pivoted: list[tuple[FloatArray, Function]] = []  # coupled translations folded into the hinge pivot
        pivot_coord = hinges[0][0] if len(hinges) == 1 and self.o.coupled_translations == "pivot" else None
        if self.o.coupled_translations not in ("pivot", "slides"):
            raise BuildError(f"coupled_translations must be pivot or slides, got {self.o.coupled_translations!r}")
        for ax in trans:
            axis = np.asarray(ax.axis, dtype=float)
            if not ax.coordinates:
                offset += axis * float(ax.function(0.0))
                continue
            coord = self.coords[ax.coordinates[0]]
            if coord.locked:
                self.locked[coord.name] = coord.default_value
                offset += axis * float(ax.function(coord.default_value))
                continue
            if _is_identity_linear(ax.function):
                offset += axis * coord.default_value
                slides.append((coord.name, axis, coord.default_value))
                continue
            driver = self.coords[coord.name]
            q0 = 0.0 if driver.motion_type == "rotational" else driver.default_value
            offset += axis * float(ax.function(q0))
            if coord.name == pivot_coord:
                pivoted.append((axis, ax.function))
                continue
            name = f"{coord.name}_{ax.name}"
            poly, _ = fit_coupling(ax.function, q0, *driver.range, degree=self.o.coupling_degree)
            self.couplings.append(_Coupling(name, coord.name, poly))
            slides.append((name, axis, 0.0))
        body.pos = _sigv(pos + _quat_rotate(q_f, offset))
        for name, axis, ref in slides:
            j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=_sigv(in_body(axis)))
            j.ref = ref
            if name in self.coords and self.coords[name].clamped:
                j.range = list(self.coords[name].range)
                j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        pivot = np.zeros(3)
        if pivoted:
            fold = np.array([q_fold[0], -q_fold[1], -q_fold[2], -q_fold[3]])
            lo, hi = self.coords[hinges[0][0]].range
            for prefix, dlo, dhi in self.o.pivot_range_deg:
                if hinges[0][0].startswith(prefix):
                    lo, hi = max(lo, math.radians(dlo)), min(hi, math.radians(dhi))
            in_frame = [(_quat_rotate(fold, a), fn) for a, fn in pivoted]
            pivot, err = fit_pivot(in_frame, hinges[0][1], lo, hi)
            self.pivot_errors[hinges[0][0]] = err
            self.pivot_residuals[b.name] = (hinges[0][0], _pivot_residual(in_frame, hinges[0][1], pivot))
        for name, axis, coord in hinges:
            j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=_sigv(axis))
            for prefix, armature in self.o.coordinate_armature:
                if name.startswith(prefix):
                    j.armature = armature
            if pivoted:
                j.pos = _sigv(pivot)
            if coord.clamped:
                j.range = list(coord.range)
                j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        for c in joint.coordinates:
            if c.locked:
                self.locked.setdefault(c.name, c.default_value)

    # -- visuals ------------------------------------------------------------------------------------------
    def visuals(self) -> None:
        children: dict[str, list[FloatArray]] = {}
        for j in self.m.joints:  # the built child position includes constant and coupled offsets
            children.setdefault(j.parent_body, []).append(np.asarray(self.bodies[j.child_body].pos, dtype=float))
        for b in self.m.bodies:
            body = self.bodies[b.name]
            ends = children.get(b.name, [])
            if b.name.startswith("calcn"):
                ends = []
            if not ends:
                if b.name.startswith(("calcn", "toes")):
                    half = [0.09, 0.015, 0.04] if b.name.startswith("calcn") else [0.025, 0.01, 0.04]
                    center = [0.09, 0.0, 0.0] if b.name.startswith("calcn") else [0.03, -0.005, 0.0]
                    body.add_geom(name=f"{b.name}_vis", type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
                                  pos=center, contype=0, conaffinity=0, group=1, material="bone", mass=0)
                elif b.name == "head":
                    body.add_geom(name=f"{b.name}_vis", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.1, 0, 0],
                                  pos=[0, 0.08, 0], contype=0, conaffinity=0, group=1, material="bone", mass=0)
                continue
            for k, end in enumerate(ends):
                if np.linalg.norm(end) < 0.02:
                    continue
                body.add_geom(name=f"{b.name}_vis{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                              fromto=[0, 0, 0, *_sigv(end)], size=[0.035 if b.name == "torso" else 0.02, 0, 0],
                              contype=0, conaffinity=0, group=1, material="bone", mass=0)

    # -- contact ---------------------------------------------------------------------------------------
    def contact(self) -> None:
        friction = {}
        for f in self.m.contact_forces:
            for g in f.geometry:
                friction[g] = f
        for g in self.m.contact_geometry:
            hc = friction.get(g.name)
            mu = hc.dynamic_friction if hc is not None else 0.8
            if isinstance(g, ContactHalfSpace):
                if g.body != "ground":
                    raise BuildError(f"half-space {g.name!r}: only a ground half-space is supported")
                q = euler_xyz_body_fixed_quat(g.orientation)
                normal = _quat_rotate(q, np.array([-1.0, 0.0, 0.0]))
                zq = np.zeros(4)
                mujoco.mju_quatZ2Vec(zq, normal)
                self.spec.worldbody.add_geom(
                    name=g.name, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1], pos=list(g.location),
                    quat=_sigv(zq), material="grid", contype=0, conaffinity=1, condim=3,
                    friction=[mu, 0.005, 0.0001], solref=list(self.o.contact_solref),
                    solimp=list(self.o.contact_solimp))
            elif isinstance(g, ContactSphere):
                self.bodies[g.body].add_geom(
                    name=g.name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[g.radius, 0, 0], pos=list(g.location),
                    material="contact", contype=1, conaffinity=0, condim=3, friction=[mu, 0.005, 0.0001],
                    solref=list(self.o.contact_solref), solimp=list(self.o.contact_solimp), mass=0)

    # -- muscles ------------------------------------------------------------------------------------------
    def _mode(self, p: ConditionalPathPoint) -> str:
        """How to represent ``p``: "retract", "always" or "never"."""
        if p.name in self.decisions:
            return self.decisions[p.name]
        mode = self.o.conditional_points
        if mode in ("always", "retract", "never"):
            return mode
        if mode == "auto":
            return "retract"  # the first pass builds every point as a retractor, then scores
        if mode != "default_pose":
            raise BuildError(f"conditional_points must be auto, retract, default_pose, always or never, "
                             f"got {mode!r}")
        c = self.coords[p.coordinate]
        return "always" if p.range[0] <= c.default_value <= p.range[1] else "never"

    def _massless_body(self, parent: str, name: str, pos: list[float]) -> mujoco.MjsBody:
        """A (nearly) massless child body that carries a moving site; registered under ``name``."""
        body = self.bodies[parent].add_body(name=name, pos=pos)
        self.bodies[name] = body
        body.mass = self.o.mover_mass
        body.ipos = [0.0, 0.0, 0.0]  # the XML writer drops an inertial whose pos was never set
        body.inertia = [self.o.mover_mass * 1e-4] * 3
        body.explicitinertial = True
        return body

    def _mover(self, p: MovingPathPoint) -> str:
        loc = []
        slides = []
        for i, (cname, fn) in enumerate(((p.x_coordinate, p.x_location), (p.y_coordinate, p.y_location),
                                         (p.z_coordinate, p.z_location))):
            if fn is None:
                loc.append(p.location[i])
                continue
            c = self.coords[cname]
            q0 = 0.0 if c.motion_type == "rotational" else c.default_value
            loc.append(float(fn(q0)))
            if p.body in self.pivot_residuals and self.pivot_residuals[p.body][0] == cname:
                fn = _corrected(fn, self.pivot_residuals[p.body][1], i)
            if not _is_constant_over(fn, *c.range):
                slides.append(("xyz"[i], i, cname, fn, q0))
        if len(slides) == 2 and slides[0][2] == slides[1][2] and self.o.moving_points == "hinge":
            return self._mover_hinge(p, loc, slides)
        if self.o.moving_points not in ("hinge", "slides"):
            raise BuildError(f"moving_points must be hinge or slides, got {self.o.moving_points!r}")
        body = self._massless_body(p.body, p.name, _sigv(loc))
        for ax, i, cname, fn, q0 in slides:
            c = self.coords[cname]
            name = f"{p.name}_{ax}"
            axis = [0.0, 0.0, 0.0]
            axis[i] = 1.0
            body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, armature=self.o.mover_armature)
            poly, _ = fit_coupling(fn, q0, *c.range, degree=self.o.coupling_degree)
            self.couplings.append(_Coupling(name, cname, poly))
        return p.name

    def _mover_hinge(self, p: MovingPathPoint, loc: list[float], slides: list) -> str:
        """A moving point whose two moving axes follow one coordinate: a site on a massless body that turns
        about a hinge at the centre of the circle fitted to the point's path (perpendicular to its plane)."""
        (_, i, cname, fx, q0), (_, k, _, fy, _) = slides
        c = self.coords[cname]
        qs = np.linspace(*c.range, 400)
        xy = np.stack([fx(qs), fy(qs)], axis=1)
        centre, radius = fit_circle(xy)
        normal = np.zeros(3)
        normal[3 - i - k] = 1.0 if (k - i) % 3 == 1 else -1.0  # e_i x e_k: positive angle turns e_i to e_k
        r = xy - centre
        p0 = np.array([float(fx(q0)), float(fy(q0))]) - centre
        angle = np.unwrap(np.arctan2(p0[0] * r[:, 1] - p0[1] * r[:, 0], r @ p0))
        pos = list(loc)
        pos[i], pos[k] = float(centre[0]), float(centre[1])
        body = self._massless_body(p.body, p.name, _sigv(pos))
        site = [0.0, 0.0, 0.0]
        site[i], site[k] = float(p0[0]), float(p0[1])
        self.mover_sites[p.name] = _sigv(site)
        name = f"{p.name}_angle"
        # armature mover_armature * radius^2: the same effective mass at the site as a slide's
        body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(normal),
                       armature=_sig(self.o.mover_armature * radius**2))
        poly, _ = fit_coupling(lambda q: np.interp(q, qs, angle), q0, *c.range, degree=self.o.coupling_degree)
        self.couplings.append(_Coupling(name, cname, poly))
        return p.name

    def _retractor(self, p: ConditionalPathPoint, prev: str, nxt: str) -> None:
        body = self._massless_body(p.body, p.name, list(p.location))
        body.add_site(name=p.name, size=[0.004, 0, 0], group=3)
        # one slide; its direction and the coupling are fitted in fit_retractors()
        name = f"{p.name}_retract"
        body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0],
                       armature=self.o.mover_armature)
        self.couplings.append(_Coupling(name, p.coordinate, np.zeros(5)))
        self.retractors.append((p, prev, nxt))

    def muscles(self) -> None:
        for mus in self.m.muscles:
            if mus.type not in ("Thelen2003Muscle", "Millard2012EquilibriumMuscle"):
                raise BuildError(f"muscle {mus.name!r}: unsupported type {mus.type}")
            t = self.spec.add_tendon(name=mus.name, width=0.004, rgba=[0.8, 0.2, 0.2, 1.0])
            for k, p in enumerate(mus.path):
                if isinstance(p, ConditionalPathPoint) and self._mode(p) == "never":
                    continue
                if isinstance(p, ConditionalPathPoint) and self._mode(p) == "retract":
                    if k == 0 or k == len(mus.path) - 1:
                        raise BuildError(f"muscle {mus.name!r}: conditional end point {p.name!r}")
                    self._retractor(p, mus.path[k - 1].name, mus.path[k + 1].name)
                elif isinstance(p, MovingPathPoint):
                    body = self.bodies[self._mover(p)]
                    body.add_site(name=p.name, pos=self.mover_sites.get(p.name, [0.0, 0.0, 0.0]),
                                  size=[0.004, 0, 0], group=3)
                else:
                    self.bodies[p.body].add_site(name=p.name, pos=list(p.location), size=[0.004, 0, 0], group=3)
                t.wrap_site(p.name)
            fit = fit_mujoco_muscle(mus)
            a = self.spec.add_actuator(name=mus.name, target=mus.name)
            a.trntype = mujoco.mjtTrn.mjTRN_TENDON
            a.dyntype = mujoco.mjtDyn.mjDYN_MUSCLE
            a.gaintype = mujoco.mjtGain.mjGAIN_MUSCLE
            a.biastype = mujoco.mjtBias.mjBIAS_MUSCLE
            a.dynprm = [fit.dynprm[0], fit.dynprm[1], 0, 0, 0, 0, 0, 0, 0, 0]
            a.gainprm = _sigv(list(fit.gainprm) + [0.0])
            a.biasprm = _sigv(list(fit.biasprm) + [0.0])
            a.lengthrange = _sigv(fit.lengthrange)
            a.ctrlrange = [mus.min_control, mus.max_control]
            a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            a.actrange = [mus.minimum_activation, 1.0]
            a.actlimited = mujoco.mjtLimited.mjLIMITED_TRUE

    # -- couplings, limit forces, metadata ------------------------------------------------------------
    def equalities(self) -> None:
        for c in self.couplings:
            data = np.zeros(mujoco.mjNEQDATA)
            data[:5] = c.polycoef
            self.spec.add_equality(name=f"{c.slide}_coupling", type=mujoco.mjtEq.mjEQ_JOINT, name1=c.slide,
                                   name2=c.coordinate, data=_sigv(data), solref=list(self.o.coupling_solref),
                                   solimp=list(self.o.coupling_solimp))

    def limit_forces(self) -> None:
        for clf in self.m.coordinate_limit_forces:
            if clf.coordinate in self.locked:
                continue
            pairs = ([(clf.name, clf.upper_stiffness, clf.lower_limit, clf.upper_limit)]
                     if clf.upper_stiffness == clf.lower_stiffness else
                     [(f"{clf.name}_lower", clf.lower_stiffness, clf.lower_limit, 1e6),
                      (f"{clf.name}_upper", clf.upper_stiffness, -1e6, clf.upper_limit)])
            for name, k, lo, hi in pairs:
                t = self.spec.add_tendon(name=name, stiffness=_sig(k), springlength=_sigv([lo, hi]))
                t.wrap_joint(clf.coordinate, 1.0)

    def metadata(self) -> None:
        s = self.spec
        s.add_text(name="musclewalk_source", data=self.m.source)
        s.add_text(name="musclewalk_version", data=__version__)
        coords = ",".join(c.name for c in self.m.coordinates)
        s.add_text(name="opensim_coordinates", data=coords)
        for name, val in self.locked.items():
            s.add_numeric(name=f"locked_{name}", data=[val], size=1)
        for mus in self.m.muscles:
            s.add_numeric(name=f"{MUSCLE_PARAMETERS_PREFIX}{mus.name}", size=len(MUSCLE_PARAMETERS),
                          data=_sigv([getattr(mus, f) for f in MUSCLE_PARAMETERS]))
            s.add_numeric(name=f"{THELEN_PARAMETERS_PREFIX}{mus.name}", size=len(THELEN_PARAMETERS),
                          data=_sigv([getattr(mus, f) for f in THELEN_PARAMETERS]))

    def scoring_range(self, name: str) -> tuple[float, float]:
        """Where conditional-point representations are scored (rad): the configured range of motion, else
        the working range."""
        lo, hi = self.coords[name].range
        for prefix, dlo, dhi in self.o.range_of_motion_deg:
            if name.startswith(prefix):
                return max(lo, math.radians(dlo)), min(hi, math.radians(dhi))
        return self.working_range(name)

    def working_range(self, name: str) -> tuple[float, float]:
        """Where retractors are fitted (rad): the coordinate's range narrowed to its CoordinateLimitForce
        limits widened by the transition."""
        lo, hi = self.coords[name].range
        for clf in self.m.coordinate_limit_forces:
            if clf.coordinate == name:
                lo = max(lo, clf.lower_limit - clf.transition)
                hi = min(hi, clf.upper_limit + clf.transition)
        return lo, hi

    def fit_retractors(self) -> None:
        """Fit each retracting conditional point's coupling polynomials (see the module docstring)."""
        if not self.retractors:
            return
        from musclewalk.model.kinematics import apply_couplings

        model = self.spec.compile()
        data = mujoco.MjData(model)
        for p, prev, nxt in self.retractors:
            c = self.coords[p.coordinate]
            qs = np.linspace(*self.working_range(p.coordinate), 241)
            slide = model.joint(f"{p.name}_retract")
            inactive = (qs < p.range[0]) | (qs > p.range[1])
            rays = []
            for q in qs[inactive]:
                mujoco.mj_resetData(model, data)
                data.qpos[int(model.joint(p.coordinate).qposadr[0])] = q
                apply_couplings(model, data)
                data.qpos[slide.qposadr[0]] = 0.0  # the retractor at the OpenSim point itself
                mujoco.mj_fwdPosition(model, data)
                rot = data.xmat[model.body(p.name).id].reshape(3, 3)
                x = data.site(p.name).xpos.copy()
                a = rot.T @ (data.site(prev).xpos - x)  # neighbours in the body frame, relative to the point
                b = rot.T @ (data.site(nxt).xpos - x)
                rays.append((a, b))
            # direction: the principal direction of the displacements onto the closest point of the line
            disp = []
            for a, b in rays:
                u = float(np.clip(np.dot(-a, b - a) / np.dot(b - a, b - a), 0.0, 1.0))
                disp.append(a + u * (b - a))
            disp_arr = np.asarray(disp)
            n = np.linalg.svd(disp_arr, full_matrices=False)[2][0]
            if np.mean(disp_arr @ n) < 0:
                n = -n
            # retraction along n: the s that brings s*n closest to the segment (a, b)
            target = np.zeros(len(qs))
            for k, (a, b) in zip(np.nonzero(inactive)[0], rays):
                best = None
                for u in np.linspace(0.0, 1.0, 201):
                    pt = a + u * (b - a)
                    sv = float(np.dot(pt, n))
                    dist = float(np.linalg.norm(pt - sv * n))
                    if best is None or dist < best[0]:
                        best = (dist, sv)
                target[k] = best[1]
            w = np.where(inactive, 0.3, 1.0)
            q0 = 0.0 if c.motion_type == "rotational" else c.default_value
            dq = qs - q0
            deg = self.o.coupling_degree
            basis = np.stack([dq**k for k in range(0, deg + 1)], axis=1)
            coef, *_ = np.linalg.lstsq(basis * w[:, None], target * w, rcond=None)
            coef = np.array(_sigv(coef))
            data_eq = np.zeros(mujoco.mjNEQDATA)
            data_eq[1 : deg + 1] = coef[1:]
            self.spec.equality(f"{p.name}_retract_coupling").data = _sigv(data_eq)
            # the constant term moves the body, so that the slide's reference (0) satisfies the coupling
            self.spec.body(p.name).pos = _sigv(np.asarray(p.location) + coef[0] * n)
            self.spec.joint(f"{p.name}_retract").axis = _sigv(n)

    def score_conditionals(self) -> dict[str, str]:
        """For each retractor, the representation whose path length best follows OpenSim's switching path.

        Score: mean absolute moment-arm plus length error (both m) over the working range, with the
        other coordinates at their defaults; the OpenSim path is evaluated on the same MuJoCo kinematics.
        """
        from musclewalk.model.kinematics import apply_couplings

        model = self.spec.compile()
        data = mujoco.MjData(model)
        choice: dict[str, str] = {}
        for p, _prev, _next in self.retractors:
            mus = next(m for m in self.m.muscles if any(q.name == p.name for q in m.path))
            qs = np.linspace(*self.scoring_range(p.coordinate), 261)
            qadr = int(model.joint(p.coordinate).qposadr[0])
            lengths: dict[str, list[float]] = {"opensim": [], "retract": [], "always": [], "never": []}
            for q in qs:
                mujoco.mj_resetData(model, data)
                data.qpos[qadr] = q
                apply_couplings(model, data)
                mujoco.mj_fwdPosition(model, data)
                fitted = data.site(p.name).xpos.copy()
                pb = model.body(p.body).id
                at_point = data.xpos[pb] + data.xmat[pb].reshape(3, 3) @ np.asarray(p.location)
                others = [data.site(q_.name).xpos.copy() if q_.name != p.name else None for q_ in mus.path]
                active = p.range[0] <= q <= p.range[1]
                for key, site in (("opensim", at_point if active else None), ("retract", fitted),
                                  ("always", at_point), ("never", None)):
                    pts = [site if o is None else o for o in others]
                    pts = [x for x in pts if x is not None]
                    lengths[key].append(float(sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:]))))
            ref = np.asarray(lengths["opensim"])
            ref_ma = -np.gradient(ref, qs)
            # OpenSim's length may jump where the point switches; leave 3 degrees either side out
            smooth = np.min(np.abs(qs[:, None] - np.asarray(p.range)[None, :]), axis=1) > math.radians(3.0)
            scores = {}
            for key in ("retract", "always", "never"):
                L = np.asarray(lengths[key])
                ma = -np.gradient(L, qs)
                # mean absolute errors: a short stretch that is off should not outweigh a good fit elsewhere
                scores[key] = float(np.mean(np.abs(ma - ref_ma)[smooth]) + np.mean(np.abs(L - ref)[smooth]))
            choice[p.name] = min(scores, key=lambda k: (round(scores[k], 9), k != "retract"))
            self.scores[p.name] = scores
        return choice

    def build(self) -> mujoco.MjSpec:
        self.world()
        for j in self.m.joints:
            self.body(j)
        if self.o.visuals:
            self.visuals()
        self.contact()
        self.muscles()
        self.equalities()
        self.limit_forces()
        self.metadata()
        self.fit_retractors()
        return self.spec


def build_spec(model: OsimModel, options: BuildOptions | None = None) -> mujoco.MjSpec:
    """Return an ``MjSpec`` for ``model``; compile it with ``spec.compile()``."""
    options = options or BuildOptions()
    if options.conditional_points != "auto":
        return _Builder(model, options).build()
    first = _Builder(model, options)
    first.build()
    return _Builder(model, options, decisions=first.score_conditionals()).build()


def conditional_point_choices(model: OsimModel, options: BuildOptions | None = None) -> dict[str, str]:
    """The representation ``conditional_points="auto"`` picks for each ConditionalPathPoint."""
    b = _Builder(model, options or BuildOptions())
    b.build()
    return b.score_conditionals()


def build_xml(osim_path: str | Path, options: BuildOptions | None = None) -> str:
    """Read an .osim file and return the MJCF text."""
    spec = build_spec(read_osim(osim_path), options)
    spec.compile()
    header = (f"<!-- Generated by musclewalk {__version__} `musclewalk model build` from "
              f"{Path(osim_path).name}. Do not edit: rebuild instead. Model credits: Delp et al. 1990; "
              "Seth, Anderson, Ong (OpenSim gait14dof22musc), CC BY 3.0. -->\n")
    return header + spec.to_xml()


def write_xml(osim_path: str | Path, out_path: str | Path, options: BuildOptions | None = None) -> Path:
    """Build and write the MJCF atomically (temp file, then rename). Returns the output path."""
    out = Path(out_path)
    text = build_xml(osim_path, options)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text(text)
    tmp.replace(out)
    return out
