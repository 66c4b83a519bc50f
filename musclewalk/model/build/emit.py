"""The MjSpec emitter: the world and its options, bodies and joints, visuals, contacts, muscles, couplings,
coordinate-limit springs and metadata, in that order (:meth:`Emitter.emit`).

It writes what the planning stages decide (:mod:`~musclewalk.model.build.joints` for CustomJoints,
:mod:`~musclewalk.model.build.points` for MovingPathPoints, :mod:`~musclewalk.model.build.conditional` for how
each ConditionalPathPoint is represented) and rounds every computed number
(:mod:`~musclewalk.model.build.rounding`). The retractors' slides are emitted with placeholder directions and
couplings; :func:`~musclewalk.model.build.conditional.fit_retractors` fits them on the compiled spec.

* Thelen2003Muscle / Millard2012EquilibriumMuscle: a MuJoCo muscle actuator on a spatial tendon through the
  path sites, activation dynamics from the file, force curves by
  :func:`musclewalk.model.muscle.fit_mujoco_muscle`.
* ContactSphere / ContactHalfSpace + HuntCrossleyForce: sphere geoms against a plane, friction from the file
  (0.8 where no force names the geometry), soft-contact parameters from :class:`BuildOptions`.
* CoordinateLimitForce: a fixed tendon on the coordinate with a dead-band spring (zero inside the limits, the
  file's stiffness, N m/rad, beyond them).

Lengths in m, angles in rad, masses in kg.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk import __version__
from musclewalk.model.build.conditional import Retractor, representation
from musclewalk.model.build.fitting import Coupling
from musclewalk.model.build.geometry import euler_xyz_body_fixed_quat, quat_mul, quat_rotate, quat_z_to
from musclewalk.model.build.joints import (
    Hinge,
    Pivot,
    Slide,
    coordinate_armature,
    fit_hinge_pivot,
    fold_rotations,
    in_body_frame,
    plan_translations,
)
from musclewalk.model.build.options import (
    MUSCLE_PARAMETERS,
    MUSCLE_PARAMETERS_PREFIX,
    THELEN_PARAMETERS,
    THELEN_PARAMETERS_PREFIX,
    BuildError,
    BuildOptions,
    integrator_enum,
)
from musclewalk.model.build.points import MoverPlan, plan_mover
from musclewalk.model.build.rounding import sig, sigv
from musclewalk.model.functions import Function
from musclewalk.model.muscle import fit_mujoco_muscle
from musclewalk.model.osim import (
    Body,
    ConditionalPathPoint,
    ContactHalfSpace,
    ContactSphere,
    Coordinate,
    Joint,
    MovingPathPoint,
    Muscle,
    OsimModel,
    PathPoint,
)

FloatArray = NDArray[np.float64]
#: site radius (m) of every path point; spatial-tendon width (m) and colour
SITE_SIZE = [0.004, 0, 0]
TENDON_WIDTH = 0.004
TENDON_RGBA = [0.8, 0.2, 0.2, 1.0]
#: the two supported muscle models (both become MuJoCo muscles with Thelen-fitted curves)
MUSCLE_TYPES = ("Thelen2003Muscle", "Millard2012EquilibriumMuscle")


class Emitter:
    """Emits an OpenSim model into a fresh ``mujoco.MjSpec`` (:attr:`spec`); :meth:`emit` runs the stages.

    ``decisions`` (point name -> ``"retract"``, ``"always"`` or ``"never"``) override
    ``options.conditional_points`` per ConditionalPathPoint.
    """

    def __init__(self, model: OsimModel, options: BuildOptions, decisions: Mapping[str, str] | None = None) -> None:
        self.model = model
        self.options = options
        self.decisions = dict(decisions or {})
        self.spec = mujoco.MjSpec()
        self.bodies: dict[str, mujoco.MjsBody] = {}
        self.couplings: list[Coupling] = []
        self.coords: dict[str, Coordinate] = {c.name: c for c in model.coordinates}
        #: locked coordinate -> value (rad or m), in the order met
        self.locked: dict[str, float] = {}
        self.retractors: list[Retractor] = []
        #: hinge coordinate -> largest error (m) of its fitted pivot
        self.pivot_errors: dict[str, float] = {}
        #: body -> (coordinate, q -> where a point fixed in the OpenSim body frame lies in the built body
        #: frame, minus its location): the moving points of a pivoted body are fitted through this
        self.pivot_residuals: dict[str, tuple[str, Function]] = {}

    def emit(self) -> mujoco.MjSpec:
        """Emit everything (retractors unfitted) and return :attr:`spec`."""
        self.world()
        for j in self.model.joints:
            self.body(j)
        if self.options.visuals:
            self.visuals()
        self.contact()
        self.muscles()
        self.equalities()
        self.limit_forces()
        self.metadata()
        return self.spec

    # -- world --------------------------------------------------------------------------------------
    def world(self) -> None:
        """Compiler settings, physics options, the scene (light, cameras, materials); the world body is
        ``ground``."""
        self.compiler_and_options()
        self.scene()

    def compiler_and_options(self) -> None:
        """Radians, autolimits, explicit inertias; timestep (s), gravity (m/s^2), integrator, solver, cone."""
        s = self.spec
        s.modelname = self.model.name
        s.compiler.degree = False
        s.compiler.autolimits = True
        s.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        s.option.timestep = self.options.timestep
        s.option.gravity = list(self.model.gravity)
        s.option.integrator = integrator_enum(self.options.integrator)
        s.option.iterations = self.options.solver_iterations
        if not self.options.warmstart:
            s.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_WARMSTART
        s.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL

    def scene(self) -> None:
        """The free camera's view, a light, the ``side`` and ``front`` tracking cameras and the materials."""
        s = self.spec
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
        """The joint's child body in its parent, with its hinges and slides (:mod:`~musclewalk.model.build.joints`).

        Raises:
            BuildError: a joint frame offset in the child, a parent not built yet, a moving massless body, or
                what :func:`~musclewalk.model.build.joints.fold_rotations` and
                :func:`~musclewalk.model.build.joints.plan_translations` refuse.
        """
        b = self.model.body(joint.child_body)
        if any(joint.location) or any(joint.orientation):
            raise BuildError(f"joint {joint.name!r}: a joint frame offset in the child body is not supported")
        parent = self.bodies.get(joint.parent_body)
        if parent is None:
            raise BuildError(f"joint {joint.name!r}: parent {joint.parent_body!r} not built yet")
        q_f = euler_xyz_body_fixed_quat(joint.orientation_in_parent)
        rot = fold_rotations(joint, self.coords)
        self.locked.update(rot.locked)
        moves = bool(rot.hinges) or any(not a.is_rotation for a in joint.spatial_transform)
        body = self._rigid_body(parent, b, sigv(quat_mul(q_f, rot.fold)), moves)

        tr = plan_translations(joint, rot.hinges, self.coords, self.options)
        self.locked.update(tr.locked)
        self.couplings.extend(tr.couplings)
        body.pos = sigv(np.asarray(joint.location_in_parent, dtype=float) + quat_rotate(q_f, tr.offset))
        self._slides(body, tr.slides, rot.fold)
        pivot = None
        if tr.pivoted:
            pivot = fit_hinge_pivot(rot.hinges[0], tr.pivoted, rot.fold, self.options)
            self.pivot_errors[rot.hinges[0].name] = pivot.error
            self.pivot_residuals[b.name] = (rot.hinges[0].name, pivot.residual)
        self._hinges(body, rot.hinges, pivot)
        for c in joint.coordinates:
            if c.locked:
                self.locked.setdefault(c.name, c.default_value)

    def _rigid_body(self, parent: mujoco.MjsBody, b: Body, quat: list[float], moves: bool) -> mujoco.MjsBody:
        """Add body ``b`` to ``parent`` with orientation ``quat`` and the file's mass (kg), centre of mass (m)
        and inertia (kg m^2); a massless body is allowed only if it does not move (``moves``)."""
        body = parent.add_body(name=b.name)
        body.quat = quat
        if b.mass > 0:
            body.mass = b.mass
            body.ipos = list(b.mass_center)
            body.fullinertia = list(b.inertia)
            body.explicitinertial = True
        elif moves:
            raise BuildError(f"body {b.name!r} moves but has no mass")
        self.bodies[b.name] = body
        return body

    def _slides(self, body: mujoco.MjsBody, slides: list[Slide], fold: FloatArray) -> None:
        """Slide joints (axes from the joint frame into the body frame); a clamped coordinate's range as limits."""
        for name, axis, ref in slides:
            j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=sigv(in_body_frame(fold, axis)))
            j.ref = ref
            if name in self.coords and self.coords[name].clamped:
                j.range = list(self.coords[name].range)
                j.limited = mujoco.mjtLimited.mjLIMITED_TRUE

    def _hinges(self, body: mujoco.MjsBody, hinges: list[Hinge], pivot: Pivot | None) -> None:
        """Hinge joints, with the configured armature (kg m^2), the fitted pivot (m) and a clamped
        coordinate's range (rad) as limits."""
        for name, axis, coord in hinges:
            j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=sigv(axis))
            armature = coordinate_armature(name, self.options)
            if armature is not None:
                j.armature = armature
            if pivot is not None:
                j.pos = sigv(pivot.position)
            if coord.clamped:
                j.range = list(coord.range)
                j.limited = mujoco.mjtLimited.mjLIMITED_TRUE

    # -- visuals ------------------------------------------------------------------------------------------
    def visuals(self) -> None:
        """Bone geoms (group 1, no contact, massless): a capsule from each body to each child further than
        2 cm, a box for each foot segment, a sphere for the head."""
        children: dict[str, list[FloatArray]] = {}
        for j in self.model.joints:  # the built child position includes constant and coupled offsets
            children.setdefault(j.parent_body, []).append(np.asarray(self.bodies[j.child_body].pos, dtype=float))
        for b in self.model.bodies:
            body = self.bodies[b.name]
            ends = [] if b.name.startswith("calcn") else children.get(b.name, [])
            if not ends:
                self._end_visual(body, b.name)
                continue
            for k, end in enumerate(ends):
                if np.linalg.norm(end) < 0.02:
                    continue
                body.add_geom(name=f"{b.name}_vis{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                              fromto=[0, 0, 0, *sigv(end)], size=[0.035 if b.name == "torso" else 0.02, 0, 0],
                              contype=0, conaffinity=0, group=1, material="bone", mass=0)

    @staticmethod
    def _end_visual(body: mujoco.MjsBody, name: str) -> None:
        """The geom of a body without children to draw a bone to: a box for a foot segment (half sizes and
        centre in m), a sphere for the head, else none."""
        if name.startswith(("calcn", "toes")):
            half = [0.09, 0.015, 0.04] if name.startswith("calcn") else [0.025, 0.01, 0.04]
            center = [0.09, 0.0, 0.0] if name.startswith("calcn") else [0.03, -0.005, 0.0]
            body.add_geom(name=f"{name}_vis", type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
                          pos=center, contype=0, conaffinity=0, group=1, material="bone", mass=0)
        elif name == "head":
            body.add_geom(name=f"{name}_vis", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.1, 0, 0],
                          pos=[0, 0.08, 0], contype=0, conaffinity=0, group=1, material="bone", mass=0)

    # -- contact ---------------------------------------------------------------------------------------
    def contact(self) -> None:
        """The ground half-space as a plane and the contact spheres, with the friction of the force that names
        them.

        Raises:
            BuildError: a half-space on a body other than ground.
        """
        friction = {g: f for f in self.model.contact_forces for g in f.geometry}
        for g in self.model.contact_geometry:
            hc = friction.get(g.name)
            mu = hc.dynamic_friction if hc is not None else 0.8
            if isinstance(g, ContactHalfSpace):
                if g.body != "ground":
                    raise BuildError(f"half-space {g.name!r}: only a ground half-space is supported")
                # OpenSim's half-space normal is its frame's -x axis
                normal = quat_rotate(euler_xyz_body_fixed_quat(g.orientation), np.array([-1.0, 0.0, 0.0]))
                self.spec.worldbody.add_geom(
                    name=g.name, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1], pos=list(g.location),
                    quat=sigv(quat_z_to(normal)), material="grid", contype=0, conaffinity=1, condim=3,
                    friction=[mu, 0.005, 0.0001], solref=list(self.options.contact_solref),
                    solimp=list(self.options.contact_solimp))
            elif isinstance(g, ContactSphere):
                self.bodies[g.body].add_geom(
                    name=g.name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[g.radius, 0, 0], pos=list(g.location),
                    material="contact", contype=1, conaffinity=0, condim=3, friction=[mu, 0.005, 0.0001],
                    solref=list(self.options.contact_solref), solimp=list(self.options.contact_solimp), mass=0)

    # -- muscles ------------------------------------------------------------------------------------------
    def _mode(self, p: ConditionalPathPoint) -> str:
        """How to represent ``p``: "retract", "always" or "never"
        (:func:`~musclewalk.model.build.conditional.representation`)."""
        return representation(p, self.options.conditional_points, self.decisions, self.coords)

    def _massless_body(self, parent: str, name: str, pos: list[float]) -> mujoco.MjsBody:
        """A (nearly) massless child body that carries a moving site; registered under ``name``."""
        body = self.bodies[parent].add_body(name=name, pos=pos)
        self.bodies[name] = body
        body.mass = self.options.mover_mass
        body.ipos = [0.0, 0.0, 0.0]  # the XML writer drops an inertial whose pos was never set
        body.inertia = [self.options.mover_mass * 1e-4] * 3
        body.explicitinertial = True
        return body

    def _mover(self, p: MovingPathPoint) -> MoverPlan:
        """Emit the body and joints of a moving point (:func:`~musclewalk.model.build.points.plan_mover`)."""
        plan = plan_mover(p, self.coords, self.options, self.pivot_residuals.get(p.body))
        body = self._massless_body(plan.parent, plan.name, plan.body_pos)
        for name, type_, axis, armature in plan.joints:
            body.add_joint(name=name, type=type_, axis=axis, armature=armature)
        self.couplings.extend(plan.couplings)
        return plan

    def _retractor(self, p: ConditionalPathPoint, prev: str, nxt: str) -> None:
        """A retracting conditional point: its site on a massless body with one slide, coupled to the point's
        coordinate; direction and coupling are placeholders until
        :func:`~musclewalk.model.build.conditional.fit_retractors`."""
        body = self._massless_body(p.body, p.name, list(p.location))
        body.add_site(name=p.name, size=SITE_SIZE, group=3)
        name = f"{p.name}_retract"
        body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0],
                       armature=self.options.mover_armature)
        self.couplings.append(Coupling(name, p.coordinate, np.zeros(5)))
        self.retractors.append(Retractor(p, prev, nxt))

    def _path_site(self, mus: Muscle, k: int, p: PathPoint) -> bool:
        """Emit the site of path point ``k`` of ``mus``; False where the point is left out (``"never"``).

        Raises:
            BuildError: a retracting conditional point at an end of the path.
        """
        if isinstance(p, ConditionalPathPoint) and self._mode(p) == "never":
            return False
        if isinstance(p, ConditionalPathPoint) and self._mode(p) == "retract":
            if k == 0 or k == len(mus.path) - 1:
                raise BuildError(f"muscle {mus.name!r}: conditional end point {p.name!r}")
            self._retractor(p, mus.path[k - 1].name, mus.path[k + 1].name)
        elif isinstance(p, MovingPathPoint):
            plan = self._mover(p)
            self.bodies[plan.name].add_site(name=p.name, pos=plan.site_pos, size=SITE_SIZE, group=3)
        else:
            self.bodies[p.body].add_site(name=p.name, pos=list(p.location), size=SITE_SIZE, group=3)
        return True

    def _actuator(self, mus: Muscle) -> None:
        """A MuJoCo muscle on the tendon ``mus.name``: activation time constants (s), fitted gain and bias
        (N, lengths in optimal fibre lengths), length range (m), control and activation ranges."""
        fit = fit_mujoco_muscle(mus)
        a = self.spec.add_actuator(name=mus.name, target=mus.name)
        a.trntype = mujoco.mjtTrn.mjTRN_TENDON
        a.dyntype = mujoco.mjtDyn.mjDYN_MUSCLE
        a.gaintype = mujoco.mjtGain.mjGAIN_MUSCLE
        a.biastype = mujoco.mjtBias.mjBIAS_MUSCLE
        a.dynprm = [fit.dynprm[0], fit.dynprm[1], 0, 0, 0, 0, 0, 0, 0, 0]
        a.gainprm = sigv(list(fit.gainprm) + [0.0])
        a.biasprm = sigv(list(fit.biasprm) + [0.0])
        a.lengthrange = sigv(fit.lengthrange)
        a.ctrlrange = [mus.min_control, mus.max_control]
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.actrange = [mus.minimum_activation, 1.0]
        a.actlimited = mujoco.mjtLimited.mjLIMITED_TRUE

    def muscles(self) -> None:
        """Each muscle: a spatial tendon through its path sites and a muscle actuator on it.

        Raises:
            BuildError: an unsupported muscle type, or what :meth:`_path_site` refuses.
        """
        for mus in self.model.muscles:
            if mus.type not in MUSCLE_TYPES:
                raise BuildError(f"muscle {mus.name!r}: unsupported type {mus.type}")
            t = self.spec.add_tendon(name=mus.name, width=TENDON_WIDTH, rgba=TENDON_RGBA)
            for k, p in enumerate(mus.path):
                if self._path_site(mus, k, p):
                    t.wrap_site(p.name)
            self._actuator(mus)

    # -- couplings, limit forces, metadata ------------------------------------------------------------
    def equalities(self) -> None:
        """A joint equality ``<joint>_coupling`` per coupling, with the coupling solver parameters."""
        for c in self.couplings:
            data = np.zeros(mujoco.mjNEQDATA)
            data[:5] = c.polycoef
            self.spec.add_equality(name=f"{c.slide}_coupling", type=mujoco.mjtEq.mjEQ_JOINT, name1=c.slide,
                                   name2=c.coordinate, data=sigv(data), solref=list(self.options.coupling_solref),
                                   solimp=list(self.options.coupling_solimp))

    def limit_forces(self) -> None:
        """Each CoordinateLimitForce of a free coordinate as a fixed tendon with a dead-band spring (N m/rad
        outside [lower, upper] rad); two tendons ``<name>_lower`` / ``<name>_upper`` where the stiffnesses
        differ."""
        for clf in self.model.coordinate_limit_forces:
            if clf.coordinate in self.locked:
                continue
            pairs = ([(clf.name, clf.upper_stiffness, clf.lower_limit, clf.upper_limit)]
                     if clf.upper_stiffness == clf.lower_stiffness else
                     [(f"{clf.name}_lower", clf.lower_stiffness, clf.lower_limit, 1e6),
                      (f"{clf.name}_upper", clf.upper_stiffness, -1e6, clf.upper_limit)])
            for name, k, lo, hi in pairs:
                t = self.spec.add_tendon(name=name, stiffness=sig(k), springlength=sigv([lo, hi]))
                t.wrap_joint(clf.coordinate, 1.0)

    def metadata(self) -> None:
        """Texts (source file, musclewalk version, OpenSim coordinate names) and numerics (locked coordinate
        values; per muscle :data:`MUSCLE_PARAMETERS` and :data:`THELEN_PARAMETERS`)."""
        s = self.spec
        s.add_text(name="musclewalk_source", data=self.model.source)
        s.add_text(name="musclewalk_version", data=__version__)
        coords = ",".join(c.name for c in self.model.coordinates)
        s.add_text(name="opensim_coordinates", data=coords)
        for name, val in self.locked.items():
            s.add_numeric(name=f"locked_{name}", data=[val], size=1)
        for mus in self.model.muscles:
            s.add_numeric(name=f"{MUSCLE_PARAMETERS_PREFIX}{mus.name}", size=len(MUSCLE_PARAMETERS),
                          data=sigv([getattr(mus, f) for f in MUSCLE_PARAMETERS]))
            s.add_numeric(name=f"{THELEN_PARAMETERS_PREFIX}{mus.name}", size=len(THELEN_PARAMETERS),
                          data=sigv([getattr(mus, f) for f in THELEN_PARAMETERS]))
