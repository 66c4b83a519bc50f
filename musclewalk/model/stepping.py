"""musclewalk's physics stepping: MuJoCo's discrete integrator with the Hill muscles' damping on the joints.

Why. The committed MJCF models use MuJoCo's built-in muscles under the ``implicitfast`` integrator, which
integrates the muscles' force-velocity damping implicitly but solves the contact and equality constraints with
the plain mass matrix. At the ankle that damping is large against the foot's inertia (soleus alone: about
40 N m s/rad, i.e. ``h D`` = 0.2 kg m^2 per 0.005 s step against 0.017 kg m^2), so a constraint force that the
solver sized for the light foot moves it 13x less than planned: under random excitation the toes sink 10-18 mm
into the ground and the coupled joints drift by up to 0.2 rad. MuJoCo's ``discrete`` integrator solves the
constraints in the damped metric ``M + h D``, which fixes both, but with the built-in muscles' damping (coupled
across joints by the tendons) it is about 3x slower.

What. :class:`HillStepper` converts a built model in place so that, every physics step (after ``mj_step1``):

- each muscle is an affine actuator holding the exact Hill force of the current state (MuJoCo's own muscle
  curves, :mod:`musclewalk.model.muscle_kernels`), applied explicitly;
- its force-velocity damping enters only the implicit velocity update, as joint damping: the diagonal of the
  muscles' damping in joint space, bounded above (activation ``max(act, ctrl)``, FV slope 2), with the damping
  force that MuJoCo adds explicitly cancelled through ``qfrc_applied``;
- the integrator is ``discrete``, so contacts and couplings are solved in the same damped metric that
  integrates the velocities (and the joint-limit springs are implicit too).

Measured (benchmarks/bench_sim.py, benchmarks/check_contact.py, tests/model/test_stepping.py): about as fast
as the MJCF alone under ``implicitfast``; feet within 6 mm of the ground surface where the MJCF alone lets
them sink 18 mm; couplings within 0.1 mm / 7 mrad; and closer to a 0.0005 s reference than the MJCF alone at the
same 0.005 s step.

Use ``stepper.forward()`` after setting a state by hand and ``stepper.step(n)`` to advance; ``prepare()`` +
``mj_fwdActuation`` give the current actuator forces, as :class:`musclewalk.envs.physics.WalkPhysics` does.
``qfrc_applied`` belongs to the stepper: put external generalised forces in :attr:`HillStepper.external`.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.model import muscle_kernels as K
from musclewalk.model.buffers import FlatView

FloatArray = NDArray[np.float64]

#: The physics choices of the environments: musclewalk's stepping with MuJoCo's rigid-tendon muscle curves
#: (:class:`HillStepper`, v1), with OpenSim's Thelen2003 muscles, elastic tendons and exact activation
#: (:class:`ThelenStepper`, v2), the same with the path correction's moments in OpenSim's sign and the path movers
#: replaced by OpenSim's path tables (``"thelen_v4"``, v4: :func:`physics_spec`), or the MJCF as it is (MuJoCo's
#: muscles and the model's own integrator, ``implicitfast`` for the committed models; v0).
PHYSICS = ("musclewalk", "mujoco", "thelen", "thelen_v4")
#: The physics choices stepped by :class:`ThelenStepper`, and the version of each.
THELEN_VERSIONS: dict[str, int] = {"thelen": 2, "thelen_v4": 4}


def physics_spec(physics: str, spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """The model edits a physics choice makes before compiling, in place (returns ``spec``): for
    ``"thelen_v4"`` the path movers are removed (:func:`musclewalk.model.paths.remove_path_movers`); the
    others use the model as built.

    Raises:
        ValueError: an unknown physics name.
    """
    if physics not in PHYSICS:
        raise ValueError(f"physics must be one of {PHYSICS}, got {physics!r}")
    if physics == "thelen_v4":
        from musclewalk.model.paths import remove_path_movers

        remove_path_movers(spec)
    return spec


class HillStepper:
    """Steps a built model (MuJoCo muscle actuators) with musclewalk's scheme; see the module docstring.

    Args:
        model: converted in place: its muscle actuators become affine (their parameters are kept here), its
            integrator ``discrete``. Needs MuJoCo >= 3.13.
        data: the mjData to step (its arrays are bound once).

    Raises:
        RuntimeError: the installed MuJoCo has no discrete integrator.
        ValueError: the model has no muscle actuator, or one with a force scale instead of a force.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if not hasattr(mujoco.mjtIntegrator, "mjINT_DISCRETE"):
            raise RuntimeError(f"musclewalk's physics needs MuJoCo >= 3.13 (the discrete integrator); this is "
                               f"{mujoco.__version__}. Use physics='mujoco' instead.")
        m = model
        muscles = np.flatnonzero(m.actuator_gaintype == mujoco.mjtGain.mjGAIN_MUSCLE)
        if muscles.size == 0:
            raise ValueError("the model has no muscle actuator (gaintype muscle) to step")
        bad = [m.actuator(int(i)).name for i in muscles
               if m.actuator_gainprm[i, 2] <= 0 or m.actuator_biasprm[i, 2] <= 0
               or m.actuator_biastype[i] != mujoco.mjtBias.mjBIAS_MUSCLE or m.actuator_actnum[i] != 1]
        if bad:
            raise ValueError(f"muscle actuators {bad} need an explicit force (gainprm[2], biasprm[2] > 0), "
                             "muscle bias and one activation")
        self.model, self.data = m, data
        self.muscles = muscles.astype(np.intp)
        #: the muscles' MuJoCo parameters as built, one row each (muscle_kernels.PARAMS_*)
        self.params = np.zeros((m.nu, K.PARAMS_SIZE))
        self.params[:, K.PARAMS_LR:K.PARAMS_LR + 2] = m.actuator_lengthrange
        self.params[:, K.PARAMS_GAIN:K.PARAMS_GAIN + 9] = m.actuator_gainprm[:, :9]
        self.params[:, K.PARAMS_BIAS:K.PARAMS_BIAS + 9] = m.actuator_biasprm[:, :9]
        # per dof: its joint and qpos address where a joint spring can carry the stiffness (hinges, slides)
        jnt = m.dof_jntid.astype(np.intp)
        one_dof = np.isin(m.jnt_type[jnt], (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE))
        qadr = np.where(one_dof, m.jnt_qposadr[jnt], -1).astype(np.intp)
        #: rows muscle_kernels.S_*: the bounds carried between steps, external forces, the model's own values
        self.state = np.zeros((K.S_SIZE, m.nv))
        self.state[K.S_BASE_DAMPING] = m.dof_damping
        self.state[K.S_BASE_STIFFNESS] = np.where(one_dof, m.jnt_stiffness[jnt], 0.0)
        self.state[K.S_BASE_SPRING] = np.where(one_dof, m.qpos_spring[np.maximum(qadr, 0)], 0.0)
        m.actuator_gaintype[muscles] = mujoco.mjtGain.mjGAIN_AFFINE
        m.actuator_biastype[muscles] = mujoco.mjtBias.mjBIAS_AFFINE
        m.actuator_gainprm[muscles] = 0.0
        m.actuator_biasprm[muscles] = 0.0
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
        d = data
        dnames = ("actuator_length", "actuator_velocity", "act", "ctrl", "qvel", "actuator_moment", "qfrc_applied",
                  "qpos")
        inames = ("moment_rownnz", "moment_rowadr", "moment_colind")
        mnames = ("actuator_gainprm", "actuator_biasprm", "dof_damping", "jnt_stiffness", "qpos_spring",
                  "actuator_actrange")
        fv, iv, mv = FlatView(d, dnames), FlatView(d, inames, np.int32), FlatView(m, mnames)
        head = [fv.offset[n] for n in dnames] + [iv.offset[n] for n in inames] + [mv.offset[n] for n in mnames[:5]]
        head += [m.nv, m.actuator_gainprm.shape[1], len(muscles)]
        if len(head) != K.P_SIZE or m.actuator_biasprm.shape[1] != m.actuator_gainprm.shape[1]:
            raise RuntimeError("the kernel's plan layout does not match this MuJoCo's arrays")
        self._plan = np.concatenate([head, muscles, m.actuator_actadr[muscles], jnt, qadr]).astype(np.intp)
        self._views = (fv, iv, mv)  # keep them alive
        self._args = (fv.flat, iv.flat, mv.flat, self._plan, self.params, self.state)
        self._prepared = False

    def _run(self, compensate: int) -> None:
        """The per-step kernel (:func:`musclewalk.model.muscle_kernels.prepare`) in mode ``compensate``."""
        K.prepare(*self._args, compensate)

    @property
    def external(self) -> FloatArray:
        """Generalised forces (N m, N; shape (nv,)) applied besides the muscles (``qfrc_applied`` is the
        stepper's: write here instead)."""
        return self.state[K.S_EXTERNAL]

    @property
    def muscle_damping(self) -> FloatArray:
        """The joint damping (N m s/rad, N s/m; shape (nv,)) the muscles add to the next physics step."""
        return self.state[K.S_DAMPING]

    @property
    def muscle_stiffness(self) -> FloatArray:
        """The joint stiffness (N m/rad, N/m; shape (nv,)) the muscles add to the next physics step, about the
        position at the last :meth:`prepare`."""
        return self.state[K.S_STIFFNESS]

    def prepare(self) -> None:
        """After ``mj_step1``: this step's muscle forces and the compensation of its joint damping and springs;
        the next step's damping and stiffness bounds (:func:`musclewalk.model.muscle_kernels.prepare`)."""
        self._run(K.COMPENSATE_CURRENT)
        self._prepared = True

    def forward(self) -> None:
        """``mj_forward`` for a state set by hand (a reset): muscle forces, damping and its compensation for
        the current state, then ``mj_forward`` (which runs ``mj_step1``'s stages with that damping)."""
        m, d = self.model, self.data
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        self._run(K.COMPENSATE_NEW)
        mujoco.mj_forward(m, d)
        self._prepared = True

    def step(self, n: int = 1) -> None:
        """``n`` physics steps holding ``data.ctrl``, from the state :meth:`forward` or :meth:`step` left.

        It ends after the last step's ``mj_step1``: positions, velocities and their sensors are current;
        for current actuator forces call :meth:`prepare` and then ``mj_fwdActuation`` (the next :meth:`step`
        then only refreshes the damping bound).
        """
        m, d = self.model, self.data
        run = self._run
        run(K.COMPENSATE_NONE if self._prepared else K.COMPENSATE_CURRENT)  # prepared: ctrl may have changed
        mujoco.mj_step2(m, d)
        for _ in range(n - 1):
            mujoco.mj_step1(m, d)
            run(K.COMPENSATE_CURRENT)
            mujoco.mj_step2(m, d)
        mujoco.mj_step1(m, d)
        self._prepared = False


class ThelenStepper(HillStepper):
    """:class:`HillStepper`'s scheme with OpenSim's Thelen2003 muscles (physics ``"thelen"``, the -v2 envs):
    elastic tendons with the fibre length as a state, and activation integrated exactly over each step
    (:mod:`musclewalk.model.thelen`), on OpenSim's knee paths (:mod:`musclewalk.model.paths`: the muscles
    crossing a knee get OpenSim's musculotendon length and knee moment arm).

    Each step the fibre length solves the tendon-fibre equilibrium (backward Euler in the fibre velocity) at
    the current musculotendon length and activation; the tendon force is applied explicitly; the
    musculotendon's stiffness over the step (tendon in series with the fibre's elasticity and damping) enters
    the implicit joint update as in :class:`HillStepper`. The activation of the next step is computed from
    ``ctrl`` and pinned through the actuator's ``actrange``, so ``data.act`` always holds it (in
    ``[minimum_activation, 1]``). After a reset (:meth:`forward`) the fibres start in static equilibrium with
    ``data.act``.

    Physics v4 (``version=4``, :data:`PHYSICS` ``"thelen_v4"``) applies the path correction's moment in
    OpenSim's sign and corrects iliopsoas over hip flexion too (:data:`musclewalk.model.paths.V4_PATH_TABLES`), for
    a model without path movers (:func:`physics_spec`). Version 2 keeps v2's sign (``F_T (r - dr)``, off OpenSim's
    knee moment by ``2 F_T dr``) so that v2 and v3 runs reproduce.

    Args:
        model: as for :class:`HillStepper`, built by musclewalk (its ``opensim_thelen_*`` numerics hold the
            Thelen parameters).
        data: the mjData to step.
        version: 2 or 4, the physics version (above).

    Raises:
        KeyError: the model has no Thelen parameters (built before musclewalk stored them).
        ValueError: another version.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, version: int = 2) -> None:
        from musclewalk.model import thelen as T
        from musclewalk.model.paths import PATH_TABLES, KneePaths

        if version not in PATH_TABLES:
            raise ValueError(f"ThelenStepper version must be 2 or 4, got {version!r}")
        tprm = T.thelen_parameters(model)
        #: the physics version (2: v2's correction sign; 4: OpenSim's, with the hip's table)
        self.version = version
        #: OpenSim's paths for the corrected muscles (:mod:`musclewalk.model.paths`): those crossing a knee, and
        #: in v4 iliopsoas over hip flexion
        self.knee_paths = kp = KneePaths(model, PATH_TABLES[version])
        super().__init__(model, data)
        self._thelen_module = T
        #: shape ``(nu, thelen.TP_SIZE)``: the Thelen parameters per actuator (``thelen.TP_*``)
        self.thelen = tprm
        #: shape ``(thelen.FB_SIZE, nu)``: the fibre state (``thelen.FB_*``: fibre tension N, fibre length m,
        #: fibre velocity m/s, previous fibre length m, tendon force N, pennation cosine, next activation)
        self.fiber = np.zeros((T.FB_SIZE, model.nu))
        model.actuator_actlimited[self.muscles] = 1
        mv = self._views[2]
        tplan = np.array([mv.offset["actuator_actrange"]], dtype=np.intp)
        corr_idx = np.full(model.nu, -1, dtype=np.intp)
        corr_idx[kp.actuators] = np.arange(len(kp.actuators))
        corr_adr = np.stack([kp.qpos_adr, kp.dof_adr]).astype(np.intp).reshape(2, len(kp.actuators))
        self._targs = (tprm, self.fiber, tplan, float(model.opt.timestep), corr_idx, corr_adr,
                       np.ascontiguousarray(kp.grid), kp.dl, kp.dr, np.zeros(model.nv),
                       1.0 if version == 4 else -1.0)

    def _run(self, compensate: int) -> None:
        # mypy cannot place the arguments of two *-tuples around a positional one
        self._thelen_module.prepare(*self._args, compensate, *self._targs)  # type: ignore[arg-type]

    def forward(self) -> None:
        self.fiber[self._thelen_module.FB_LENGTH] = 0.0  # a reset: start the equilibrium solve afresh
        super().forward()


def make_stepper(physics: str, model: mujoco.MjModel, data: mujoco.MjData) -> HillStepper | None:
    """The stepper of a physics choice (:data:`PHYSICS`): :class:`HillStepper` for ``"musclewalk"``,
    :class:`ThelenStepper` for ``"thelen"`` (version 2) and ``"thelen_v4"`` (version 4; ``model`` compiled from
    :func:`physics_spec`) (each converts ``model`` in place), None for ``"mujoco"`` (plain ``mj_step`` of the
    model as built).

    Raises:
        ValueError: an unknown physics name.
    """
    if physics not in PHYSICS:
        raise ValueError(f"physics must be one of {PHYSICS}, got {physics!r}")
    if physics == "mujoco":
        return None
    if physics in THELEN_VERSIONS:
        return ThelenStepper(model, data, version=THELEN_VERSIONS[physics])
    return HillStepper(model, data)
