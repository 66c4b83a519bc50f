"""Physics of the walking task: stepping and named, vectorised read-outs of a built gait14dof22musc model.

Kept apart from the task (reward, episodes): :class:`WalkPhysics` knows the model and its state, nothing of the
reference or the reward. It keeps ``data`` "forward-complete": after :meth:`WalkPhysics.reset` and after every
:meth:`WalkPhysics.step`, the kinematic and velocity quantities (``xpos``, ``cvel``, tendon and actuator lengths
and velocities, contacts) and the actuator forces belong to the current ``qpos``, ``qvel`` and ``act``. It does
so without extra physics work by splitting each ``mj_step`` into ``mj_step1`` (position/velocity stages) and
``mj_step2`` (forces, integration): the trailing ``mj_step1`` of one control step is the leading half of the
next. The stepping is musclewalk's (:class:`~musclewalk.model.stepping.HillStepper`: discrete integrator, the
muscles' damping on the joints) or, with ``physics="mujoco"``, plain ``mj_step`` of the model as built
(trajectories bit-identical to it).

Ground reaction forces are those of the last physics sub-step (constraint forces are solved in ``mj_step2``),
read by MuJoCo ``contact`` sensors (net force of all contacts between a foot subtree and the ground, in the ground
frame); their moments are taken about the current whole-body centre of mass, so they do not grow with the
distance walked.

Speed: the observation is one compiled pass (:func:`musclewalk.envs.readout.observe`, numba) over a zero-copy
float64 view of ``mjData``'s buffer (all the arrays it reads live there): a planned gather plus the Euler angles,
fibre state, foot moments and pelvis-relative positions; body linear velocities come from ``framelinvel``
sensors that :func:`instrument` adds.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.envs.layout import BODIES, ObservationLayout, walk_layout
from musclewalk.envs.readout import clip_excitation, observe
from musclewalk.model.buffers import FlatView
from musclewalk.model.fiber import muscle_parameters
from musclewalk.model.kinematics import apply_couplings, coordinate_reader
from musclewalk.model.simulate import contact_geoms
from musclewalk.model.stepping import PHYSICS, ThelenStepper, make_stepper

FloatArray = NDArray[np.float64]

#: The warnings after which MuJoCo resets the state (a physics blow-up).
#: contact-sensor data bits (mjtConDataField: found, force, torque, dist, pos, ...) and its net-force reduction
_CONDATA_FORCE, _CONDATA_TORQUE, _CONDATA_POS = 1 << 1, 1 << 2, 1 << 4
_REDUCE_NETFORCE = 3
_BLOWUP_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                    mujoco.mjtWarning.mjWARN_BADQACC)


def euler_xyz(R: FloatArray) -> FloatArray:
    """Body-fixed (intrinsic) XYZ Euler angles of rotation matrices, as OpenSim's
    ``convertRotationToBodyFixedXYZ``: ``R = Rx(a) @ Ry(b) @ Rz(c)``.

    Args:
        R: shape ``(..., 9)`` or ``(..., 3, 3)``, row-major rotation matrices (MuJoCo's ``xmat``).

    Returns:
        shape ``(..., 3)``: ``(a, b, c)`` in rad, ``b`` in [-pi/2, pi/2].
    """
    m = np.asarray(R, dtype=np.float64)
    m = m.reshape(m.shape[:-2] + (9,)) if m.shape[-2:] == (3, 3) else m
    a = np.arctan2(-m[..., 5], m[..., 8])
    b = np.arcsin(np.clip(m[..., 2], -1.0, 1.0))
    c = np.arctan2(-m[..., 1], m[..., 0])
    return np.stack([a, b, c], axis=-1)


def instrument(spec: mujoco.MjSpec, bodies: tuple[str, ...] = BODIES) -> mujoco.MjSpec:
    """Add the sensors :class:`WalkPhysics` reads (in place; returns ``spec``): ``framelinvel`` of each observed
    body's frame origin, ``subtreelinvel`` of the pelvis (the whole-body centre-of-mass velocity), and per foot a
    ``contact`` sensor between the calcn subtree (calcn + toes) and the ground plane reporting the net force,
    its torque and the force-weighted contact centroid (global frame; the force is the one on the ground), and
    per colliding sphere geom a ``contact`` sensor of its net force on the ground (:meth:`WalkPhysics.sphere_loads`).
    Sensors do not change the dynamics."""
    ground = next((g.name for g in spec.geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE), None)
    if ground is None:
        raise ValueError("the model has no ground plane (a geom of type plane) for the feet to stand on")
    for g in spec.geoms:
        if g.type == mujoco.mjtGeom.mjGEOM_SPHERE and (g.contype or g.conaffinity):
            if not g.name:
                raise ValueError("every colliding sphere geom needs a name (its load sensor is named after it)")
            s = spec.add_sensor(name=f"musclewalk_sphere_{g.name}", type=mujoco.mjtSensor.mjSENS_CONTACT,
                                objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=g.name,
                                reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=ground)
            s.intprm[0] = _CONDATA_FORCE
            s.intprm[1] = _REDUCE_NETFORCE
            s.intprm[2] = 1
    for side in ("r", "l"):
        s = spec.add_sensor(name=f"musclewalk_grf_{side}", type=mujoco.mjtSensor.mjSENS_CONTACT,
                            objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=f"calcn_{side}",
                            reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=ground)
        s.intprm[0] = _CONDATA_FORCE | _CONDATA_TORQUE | _CONDATA_POS
        s.intprm[1] = _REDUCE_NETFORCE
        s.intprm[2] = 1  # one slot: the net force
    for b in bodies:
        spec.add_sensor(name=f"musclewalk_linvel_{b}", type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
                        objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=b)
    spec.add_sensor(name="musclewalk_com_vel", type=mujoco.mjtSensor.mjSENS_SUBTREELINVEL,
                    objtype=mujoco.mjtObj.mjOBJ_BODY, objname="pelvis")
    return spec


class WalkPhysics:
    """A built gait14dof22musc-style model (instrumented by :func:`instrument`) and its state, with the task's
    read-outs.

    Args:
        model: a model built by :mod:`musclewalk.model.build` (3-D or planar) and passed through
            :func:`instrument`.
        bodies: the bodies of the observation (default :data:`~musclewalk.envs.layout.BODIES`).
        physics: ``"musclewalk"`` (default): :class:`~musclewalk.model.stepping.HillStepper` steps the model
            (converted in place: discrete integrator, the muscles' damping on the joints); ``"thelen"``: the same
            scheme with OpenSim's Thelen2003 muscles, elastic tendons and exact activation
            (:class:`~musclewalk.model.stepping.ThelenStepper`; the fibre read-outs come from its fibre state);
            ``"mujoco"``: plain ``mj_step`` of the model as built (MuJoCo's muscles, its own integrator).
    """

    _ARRAYS = ("qpos", "qvel", "act", "xpos", "xmat", "cvel", "subtree_com", "actuator_length",
               "actuator_velocity", "actuator_force", "cfrc_ext", "sensordata")

    def __init__(self, model: mujoco.MjModel, bodies: tuple[str, ...] = BODIES, physics: str = "musclewalk") -> None:
        if physics not in PHYSICS:
            raise ValueError(f"physics must be one of {PHYSICS}, got {physics!r}")
        self.model = model
        self.data = mujoco.MjData(model)
        self.scheme = physics
        self.stepper = make_stepper(physics, model, self.data)
        self._ctrl = self.data.ctrl  # a view: MjData's attribute access builds a new one on every call
        m = model
        self.muscles = tuple(m.actuator(i).name for i in range(m.nu))
        self.muscle_parameters = muscle_parameters(m)
        names, qadr, locked = coordinate_reader(m)
        self.coordinates = tuple(names)
        free = qadr >= 0
        dof = np.array([m.joint(n).dofadr[0] if f else 0 for n, f in zip(names, free)], dtype=np.intp)
        self.free_coordinates = tuple(n for n, f in zip(names, free) if f)
        self._all_dofs = np.arange(m.nv, dtype=np.intp)
        ids = np.array([m.body(b).id for b in bodies], dtype=np.intp)
        self._pelvis = int(m.body("pelvis").id)
        self._pelvis_ty_qadr = int(qadr[names.index("pelvis_ty")])
        self._spheres = np.array([g for g in contact_geoms(m) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE])
        self._sphere_sensors = np.array([model.sensor(f"musclewalk_sphere_{model.geom(int(g)).name}").adr[0] + 1
                                         for g in self._spheres], dtype=np.intp)  # y (up) of the force
        self.layout: ObservationLayout = walk_layout(self.muscles, self.coordinates, bodies)
        L = self.layout
        buf = self._buf = FlatView(self.data, self._ARRAYS)
        xyz = np.arange(3)

        def sensor(name: str) -> NDArray[np.intp]:
            s = m.sensor(name)
            return buf.at("sensordata", s.adr[0] + np.arange(s.dim[0]))

        idx = np.zeros(L.size, dtype=np.intp)
        idx[L["body_pos"].slice] = buf.at("xpos", (3 * ids[:, None] + xyz).ravel())
        idx[L["body_vel"].slice] = np.concatenate([sensor(f"musclewalk_linvel_{b}") for b in bodies])
        idx[L["body_vel_rot"].slice] = buf.at("cvel", (6 * ids[:, None] + xyz).ravel())
        nu = m.nu
        idx[L["muscle_activation"].slice] = buf.at("act", np.arange(nu))
        idx[L["joint_pos"].slice] = buf.at("qpos", np.maximum(qadr, 0))
        idx[L["joint_vel"].slice] = buf.at("qvel", dof)
        idx[L["mass_center_pos"].slice] = buf.at("subtree_com", 3 * self._pelvis + xyz)
        idx[L["mass_center_vel"].slice] = sensor("musclewalk_com_vel")
        self._obs_idx = idx
        # constants: locked coordinates and their zero speeds
        jp, jv = L["joint_pos"], L["joint_vel"]
        const_idx = np.concatenate([jp.start + np.flatnonzero(~free), jv.start + np.flatnonzero(~free)])
        const_val = np.concatenate([locked[~free], np.zeros(int((~free).sum()))])
        self._locked, self._locked_values = ~free, locked[~free]
        # the compiled read-out's plans (musclewalk.envs.readout.observe)
        nb = len(bodies)
        # Euler angles from xmat entries (5, nb): R12, R01, R22, R00, R02, into body_pos_rot (a, b, c per body)
        rot_idx = buf.at("xmat", 9 * ids[None, :] + np.array([5, 1, 8, 0, 2])[:, None])
        rot_at = L["body_pos_rot"].start + 3 * np.arange(nb)[None, :] + xyz[:, None]
        # fibre state from the musculotendon state (3, nu): length, velocity, force
        mtu_idx = np.stack([buf.at(a, np.arange(nu)) for a in ("actuator_length", "actuator_velocity",
                                                               "actuator_force")])
        fib_at = np.stack([L[b].start + np.arange(nu) for b in
                           ("muscle_fiber_force", "muscle_fiber_length", "muscle_fiber_velocity")])
        mp = self.muscle_parameters
        fib_prm = np.stack([mp.tendon_slack_length, mp.fiber_width, 1e-6 * mp.optimal_fiber_length])
        # ground reaction per foot: the contact sensor's (force on the ground, torque, centroid) and the COM
        com = buf.at("subtree_com", 3 * self._pelvis + xyz)
        grf_idx = np.array([np.concatenate([buf.at("sensordata", m.sensor(f"musclewalk_grf_{s}").adr[0]
                                                   + np.arange(9)), com]) for s in "rl"], dtype=np.intp)
        grf_at = L["foot_r_force"].start + np.arange(12, dtype=np.intp).reshape(2, 6)
        feet = ("foot_r_force", "foot_r_torque", "foot_l_force", "foot_l_torque")
        if [L[b].start for b in feet] != [int(grf_at[0, 0]) + 3 * k for k in range(4)]:
            raise RuntimeError(f"the layout must hold {', '.join(feet)} contiguously, in this order")
        self._obs = np.zeros(L.size)
        # pelvis-relative horizontal positions: x and z of body_pos, mass_center_pos, pelvis_tx and pelvis_tz
        rel_x = [L["body_pos"].start + 3 * k for k in range(nb)] + [L["mass_center_pos"].start,
                                                                   L.index("joint_pos", "pelvis_tx")]
        rel_z = [L["body_pos"].start + 3 * k + 2 for k in range(nb)] + [L["mass_center_pos"].start + 2,
                                                                       L.index("joint_pos", "pelvis_tz")]
        px, pz = buf.at("xpos", 3 * self._pelvis), buf.at("xpos", 3 * self._pelvis + 2)
        self._rel = np.array([rel_x + rel_z, [px] * len(rel_x) + [pz] * len(rel_z)], dtype=np.intp)
        # elastic tendons: the fibre is the stepper's state (rows force, length, velocity), else rigid read-outs
        fib_src = self.stepper.fiber if isinstance(self.stepper, ThelenStepper) else np.zeros((3, 0))
        self._plan = (self._obs_idx, const_idx, const_val, rot_idx, rot_at, mtu_idx, fib_at, fib_prm, fib_src,
                      grf_idx, grf_at, self._rel)

    # -- state ---------------------------------------------------------------------------------------
    @property
    def external(self) -> FloatArray:
        """Generalised forces (N m, N; shape ``(nv,)``, read-only view) applied besides the muscles, as set by
        :meth:`set_external` (zero after :meth:`reset`)."""
        ext = self.data.qfrc_applied if self.stepper is None else self.stepper.external
        view = ext.view()
        view.flags.writeable = False
        return view

    def set_external(self, forces: FloatArray) -> None:
        """Apply generalised forces ``forces`` (N m, N; shape ``(nv,)``; an exoskeleton's joint torques) besides
        the muscles from the next :meth:`step` on, held until changed.

        With musclewalk's steppers ``qfrc_applied`` also carries the muscles' damping compensation for the step
        already prepared, so it is shifted by the change (the first sub-step sees the new forces too); with
        ``physics='mujoco'`` it is ``qfrc_applied`` itself."""
        f = np.asarray(forces, dtype=np.float64)
        if f.shape != (self.model.nv,) or not np.all(np.isfinite(f)):
            raise ValueError(f"external forces must be finite, shape ({self.model.nv},), got shape {f.shape}")
        self.set_external_at(self._all_dofs, f)

    def set_external_at(self, dofs: NDArray[np.intp], values: FloatArray) -> None:
        """:meth:`set_external` of the degrees of freedom ``dofs`` only (shape ``(k,)`` each; the others keep
        theirs): the per-step path of an exoskeleton's torques. ``values`` must be finite (not checked here)."""
        if self.stepper is None:
            self.data.qfrc_applied[dofs] = values
            return
        ext = self.stepper.external
        self.data.qfrc_applied[dofs] += values - ext[dofs]
        ext[dofs] = values

    @property
    def time(self) -> float:
        return float(self.data.time)

    def reset(self, qpos: FloatArray | None = None, qvel: FloatArray | None = None,
              activation: float | FloatArray | None = None, clearance: float | None = 0.0) -> None:
        """Reset to ``qpos``/``qvel`` (default: the model's default pose at rest), make the coupled slides
        consistent, optionally lift or lower the pelvis so the lowest foot sphere is ``clearance`` (m) above the
        ground (None: keep ``pelvis_ty``), set activations, and run ``mj_forward``."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        if self.stepper is not None:
            self.stepper.external[:] = 0.0
        if qpos is not None:
            d.qpos[:] = qpos
        if qvel is not None:
            d.qvel[:] = qvel
        if activation is not None:
            d.act[:] = activation
        apply_couplings(m, d)
        if clearance is not None:
            mujoco.mj_kinematics(m, d)
            lowest = float(np.min(d.geom_xpos[self._spheres, 1] - m.geom_size[self._spheres, 0]))
            d.qpos[self._pelvis_ty_qadr] += clearance - lowest
        if self.stepper is not None:
            self.stepper.forward()
        else:
            mujoco.mj_forward(m, d)

    def step(self, ctrl: NDArray[np.floating], n_substeps: int) -> bool:
        """Hold excitations ``ctrl`` (shape ``(nu,)``, float; clipped to [0, 1]) for ``n_substeps`` physics steps.

        Returns:
            True if MuJoCo reported a blow-up (bad qpos / qvel / qacc). MuJoCo then resets the state itself
            (time goes back to 0), which is how it is detected without reading the warning counters.

        Raises:
            ValueError: ``ctrl`` holds a NaN (nothing is stepped).
        """
        m, d = self.model, self.data
        t = d.time
        bad = clip_excitation(ctrl, self._ctrl)
        if bad >= 0:
            raise ValueError(f"excitation contains NaN at muscle index {bad}")
        st = self.stepper
        if st is None:
            mujoco.mj_step2(m, d)
            for _ in range(n_substeps - 1):
                mujoco.mj_step1(m, d)
                mujoco.mj_step2(m, d)
            mujoco.mj_step1(m, d)
        else:
            st.step(n_substeps)
            st.prepare()
        mujoco.mj_fwdActuation(m, d)
        return d.time <= t

    # -- read-outs -------------------------------------------------------------------------------------
    def coordinate_values(self) -> FloatArray:
        """OpenSim coordinate values, shape ``(17,)``, rad / m (locked ones at their values; a new array)."""
        q = self._buf.flat[self._obs_idx[self.layout["joint_pos"].slice]]
        q[self._locked] = self._locked_values
        return q

    def coordinate_speeds(self) -> FloatArray:
        """OpenSim coordinate speeds, shape ``(17,)``, rad/s / m/s (0 for locked ones; a new array)."""
        qd = self._buf.flat[self._obs_idx[self.layout["joint_vel"].slice]]
        qd[self._locked] = 0.0
        return qd

    @property
    def contact_spheres(self) -> tuple[str, ...]:
        """Names of the foot contact spheres, in :meth:`sphere_loads` order (OpenSim's ContactSphere names:
        ``r_heel``, ``r_toe1``, ``r_toe2``, ``l_heel``, ...)."""
        m = self.model
        return tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g)) or f"geom{g}" for g in self._spheres)

    def sphere_loads(self) -> FloatArray:
        """Vertical ground reaction on each foot sphere (N, >= 0), shape ``(n_spheres,)`` in
        :attr:`contact_spheres` order: the net force of that sphere's contacts in the last physics sub-step, as
        the feet's ground reaction forces of the observation (per-sphere ``contact`` sensors, :func:`instrument`).

        (Reading ``mj_contactForce`` here instead would be wrong: after a step ``data`` holds the next sub-step's
        contacts, already numbered for constraint rows the solver has not filled yet.)"""
        return np.clip(-self.data.sensordata[self._sphere_sensors], 0.0, None)

    def pelvis_height(self) -> float:
        """Height of the pelvis origin above the ground (m)."""
        return float(self.data.xpos[self._pelvis, 1])

    def observation(self, absolute_positions: bool = False) -> FloatArray:
        """The observation vector in :attr:`layout` order, shape ``(296,)``, float64 (units per block).

        Returns a view of an internal buffer that the next call overwrites: copy it to keep it.
        """
        observe(self._buf.flat, self._obs, *self._plan, not absolute_positions)
        return self._obs
