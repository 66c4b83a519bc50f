"""The walking task: gait14dof22musc tracks a real human gait cycle at a target speed.

Physics read-outs live in :mod:`musclewalk.envs.physics`, reward terms in :mod:`musclewalk.envs.rewards`,
defaults in :class:`musclewalk.envs.config.WalkConfig`; this module joins them into a gymnasium ``Env``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from musclewalk.envs.assist import FRONTAL_ASSIST_GAINS, assist_forces, assist_targets
from musclewalk.envs.config import WalkConfig
from musclewalk.envs.layout import ObservationLayout, with_phase
from musclewalk.envs.physics import WalkPhysics, instrument
from musclewalk.envs.rewards import goal_reward, imitation_reward, tracking_errors
from musclewalk.model.assets import MODELS, load_spec, resolve_model
from musclewalk.model.stepping import physics_spec
from musclewalk.motion.reference import ReferenceMotion, load_default, load_treadmill

if TYPE_CHECKING:
    from musclewalk.model.visuals import BodyRenderer

FloatArray = NDArray[np.float64]

#: Steps of reference sampled at reset (most falls come sooner); longer episodes double the table as they go.
_REFERENCE_CHUNK = 128


def load_reference(name: str) -> ReferenceMotion:
    """``'overground'``, ``'treadmill'`` or a path to a ``.mot`` in gait14dof22musc coordinates (its 17, no other
    column: ``musclewalk motion convert`` writes one); a file without them, or without a gait cycle, is an error
    naming it."""
    if name == "overground":
        return load_default()
    if name == "treadmill":
        return load_treadmill()
    if not Path(name).is_file():
        raise FileNotFoundError(f"reference {name!r} is neither 'overground', 'treadmill' nor a .mot file")
    from musclewalk.motion.data import GAIT14DOF22MUSC_COORDINATES as COORDS
    from musclewalk.motion.mot import MotionFileError, read_mot

    try:
        table = read_mot(name, known_columns=COORDS, required_columns=COORDS)
    except MotionFileError as exc:
        if exc.reason not in ("unknown column", "required column is missing"):
            raise
        raise MotionFileError(exc.path, exc.line, exc.column, f"{exc.reason}: a reference holds the "
                              f"{len(COORDS)} coordinates of gait14dof22musc ({', '.join(COORDS)}); convert "
                              "another model's motion with `musclewalk motion convert`") from None
    try:
        return ReferenceMotion.from_table(table)
    except (KeyError, ValueError) as exc:  # no gait cycle in it, ...: they name the table, name the file
        raise ValueError(f"reference {name}: {exc.args[0] if exc.args else exc}") from exc


#: How far (rad) a reference's rotational coordinate may leave the model's OpenSim range before it is refused:
#: wide enough for recordings that graze a range end, far too narrow for degrees read as radians.
REFERENCE_RANGE_MARGIN = 0.5


def check_reference_ranges(reference: ReferenceMotion, ranges: Mapping[str, tuple[float, float]], source: str,
                           margin: float = REFERENCE_RANGE_MARGIN) -> None:
    """Raise ``ValueError`` naming ``source``, the coordinate and the value when a coordinate of the reference's
    mean cycle lies more than ``margin`` (rad) outside its range in ``ranges`` (name -> (min, max), rad; the
    rotational coordinates of the model's ``.osim``): degrees stored as radians, or another model's
    coordinates."""
    for k, name in enumerate(reference.coordinate_names):
        if name not in ranges:
            continue
        lo, hi = ranges[name]
        values = reference.cycle_positions[:, k]
        worst = float(values[np.argmax(np.maximum(lo - values, values - hi))])
        if worst < lo - margin or worst > hi + margin:
            raise ValueError(
                f"reference {source}: {name} reaches {worst:.3f} rad ({math.degrees(worst):.1f} deg), outside the "
                f"model's range [{lo:.3f}, {hi:.3f}] rad by more than {margin} rad; are degrees stored as radians "
                "(inDegrees=no) or is it another model's coordinate?")


@functools.lru_cache(maxsize=8)
def opensim_ranges(model: str) -> Mapping[str, tuple[float, float]]:
    """Rotational coordinate ranges (rad) of a packaged model's ``.osim`` (empty for an MJCF path); read once per
    process, since every env of a vectorised run asks for the same model's."""
    from musclewalk.model.osim import read_osim

    if model not in MODELS:
        return {}
    return MappingProxyType({c.name: c.range for c in read_osim(MODELS[model][1]).coordinates
                             if c.motion_type == "rotational"})


def wearer_spec(cfg: WalkConfig) -> mujoco.MjSpec:
    """The model of ``cfg`` as an editable spec, with its physics' edits (:func:`~musclewalk.model.stepping.
    physics_spec`), its impairment, its device's cuffs, its feet's torsional friction and its physics timestep
    applied."""
    spec = physics_spec(cfg.physics, load_spec(cfg.model))
    if cfg.impairment is not None:
        from musclewalk.model.impairments import apply_impairment, load_impairment

        apply_impairment(spec, load_impairment(cfg.impairment))
    if cfg.device is not None:
        from musclewalk.model.devices import add_cuffs, load_device

        add_cuffs(spec, load_device(cfg.device))
    if cfg.foot_torsional_friction > 0:
        set_torsional_friction(spec, cfg.foot_torsional_friction)
    if cfg.physics_timestep is not None:
        spec.option.timestep = cfg.physics_timestep
    return spec


def set_torsional_friction(spec: mujoco.MjSpec, torsional: float) -> None:
    """Give every foot contact sphere (the sphere geoms that collide, ``contype`` 1) torsional friction
    ``torsional`` (m) with MuJoCo's ``condim`` 4, in place. MuJoCo takes the larger of the two geoms' values,
    so the ground plane's own (5 mm) is the floor."""
    n = 0
    for g in spec.geoms:
        if g.type == mujoco.mjtGeom.mjGEOM_SPHERE and g.contype:
            g.condim = 4
            g.friction = [g.friction[0], torsional, g.friction[2]]
            n += 1
    if n == 0:
        raise ValueError("foot_torsional_friction: the model has no colliding sphere geoms (foot contacts)")


class WalkEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Walk with 22 Hill-type muscles, tracking a real gait cycle (``musclewalk/Walk3D-v3``, ``Walk2D-v2``).

    ## Model
    OpenSim's ``gait14dof22musc`` (3-D: 14 DoF, or its planar variant: 9 DoF) built into MuJoCo by
    :mod:`musclewalk.model.build`; Y up, X forward, Z to the right. Physics timestep 0.005 s.
    ``physics='thelen'`` (v2) has OpenSim's Thelen2003 muscles (:class:`~musclewalk.model.stepping.ThelenStepper`,
    :mod:`musclewalk.model.thelen`): elastic tendons with the fibre length as a state (the tendon-fibre
    equilibrium solved every step, backward Euler in the fibre velocity), the Thelen curves and constant-thickness
    pennation of the ``.osim``, and OpenSim's activation law integrated exactly over each step (activation in
    [0.01, 1]), and OpenSim's knee paths for the muscles crossing a knee (:mod:`musclewalk.model.paths`);
    isometric moments at hip, knee and ankle within 1 % of OpenSim 4.6 (``benchmarks/check_muscles.py``).
    Its stepping is v1's. ``physics='musclewalk'`` (v1) steps it with :class:`~musclewalk.model.stepping.HillStepper`:
    MuJoCo's ``discrete`` integrator, each muscle's exact Hill force applied explicitly every step, and bounds
    of the muscles' damping and stiffness as implicit joint terms, so contacts and couplings are solved in the
    same damped metric that integrates the velocities (under random excitation the feet stay within 6 mm of
    the ground surface, the coupled joints within 0.1 mm / 7 mrad). ``physics='mujoco'`` (v0) steps the MJCF
    as built: MuJoCo's muscles under ``implicitfast``, whose constraint solve ignores the muscles' damping
    (feet sink up to 18 mm).

    ## Action space
    ``Box(0, 1, (22,), float32)``: muscle excitations in actuator order (``env.unwrapped.muscles``: abd_r,
    add_r, hamstrings_r, bifemsh_r, glut_max_r, iliopsoas_r, rect_fem_r, vasti_r, gastroc_r, soleus_r,
    tib_ant_r, then the same for the left leg), held for ``control_dt`` (0.01 s, 2 physics steps). Activation
    follows with time constants 0.01 s / 0.04 s. Values outside [0, 1] are clipped; a NaN or a wrong shape
    raises ``ValueError``.

    ## Observation space
    ``Box(-inf, inf, (296,), float32)``, in the layout of osim-rl's ``state_desc`` (``env.observation_layout``
    names every block, its slice, units and element labels; ``env.observation_structure`` gives the sizes):

    | slice   | block                 | size | units      | content                                         |
    |---------|-----------------------|------|------------|-------------------------------------------------|
    | 0:39    | body_pos              | 13x3 | m          | body origins (bodies below), x y z each         |
    | 39:78   | body_vel              | 13x3 | m/s        | their linear velocities, ground frame           |
    | 78:117  | body_pos_rot          | 13x3 | rad        | orientations, body-fixed XYZ Euler (OpenSim's)  |
    | 117:156 | body_vel_rot          | 13x3 | rad/s      | angular velocities, ground frame                |
    | 156:178 | muscle_fiber_force    | 22   | N          | fibre tension (tendon tension / cos pennation)  |
    | 178:200 | muscle_fiber_length   | 22   | m          | fibre length (v2: its state; v0/v1: rigid tendon)|
    | 200:222 | muscle_fiber_velocity | 22   | m/s        | fibre lengthening velocity                      |
    | 222:244 | muscle_activation     | 22   | 1          | activation                                      |
    | 244:261 | joint_pos             | 17   | rad, m     | the 17 OpenSim coordinates, locked ones too     |
    | 261:278 | joint_vel             | 17   | rad/s, m/s | their speeds (0 for locked ones)                |
    | 278:281 | mass_center_pos       | 3    | m          | whole-body centre of mass                       |
    | 281:284 | mass_center_vel       | 3    | m/s        | its velocity                                    |
    | 284:287 | foot_r_force          | 3    | N          | ground reaction force on calcn_r + toes_r       |
    | 287:290 | foot_r_torque         | 3    | N m        | its moment about the whole-body centre of mass  |
    | 290:293 | foot_l_force          | 3    | N          | ground reaction force on calcn_l + toes_l       |
    | 293:296 | foot_l_torque         | 3    | N m        | its moment about the whole-body centre of mass  |

    With ``phase_observation=True`` the vector has 298 entries: a block ``phase`` (298 = 296 + 2, unitless)
    holds ``sin(2 pi phase)`` and ``cos(2 pi phase)`` of the reference phase the imitation reward compares
    against (the reward depends on it; without it the policy must infer it).

    Bodies, in order: pelvis, femur_r, tibia_r, talus_r, calcn_r, toes_r, femur_l, tibia_l, talus_l, calcn_l,
    toes_l, torso, head. Coordinates, in order: pelvis_tilt, pelvis_list, pelvis_rotation, pelvis_tx, pelvis_ty,
    pelvis_tz, hip_flexion_r, hip_adduction_r, hip_rotation_r, knee_angle_r, ankle_angle_r, then the left leg,
    lumbar_extension (hip_rotation and lumbar_extension are locked in gait14dof22musc; the planar model also
    locks pelvis_list, pelvis_rotation, pelvis_tz and hip_adduction).

    By default horizontal positions (x and z of ``body_pos`` and ``mass_center_pos``, and the ``pelvis_tx`` and
    ``pelvis_tz`` coordinates) are relative to the pelvis origin, so the vector stays stationary as the model
    walks (the pelvis entries are then 0); ``absolute_positions=True`` gives ground-frame values. Ground
    reaction forces are those of the last physics sub-step, in the ground frame. The foot moments are taken
    about the whole-body centre of mass (MuJoCo's ``cfrc_ext`` reference point, at the start of that sub-step),
    not the ground origin, so they do not grow with the distance walked; the moment about another point ``p``
    is ``torque + (com - p) x force``.

    ## Rewards (``musclewalk.envs.rewards``; weights and scales in :class:`~musclewalk.envs.config.WalkConfig`)
    ``reward = 0.6 * imitation + 0.4 * goal - effort_weight * effort`` with
    ``goal = exp(-8 (dvx^2 + dvz^2))`` (pelvis velocity error against ``target_velocity`` forward and 0
    sideways), ``imitation = 0.75 exp(-2 mse_pos) + 0.25 exp(-0.1 mse_vel)`` over ``imitation_coordinates``
    (knees, hip flexion and adduction, ankles, pelvis rotation, tilt, list; those the model locks are dropped)
    against the reference's mean cycle at the current phase ``phase0 + t / cycle_duration``, and
    ``effort = sum(activation^2)`` (weight 0 by default). ``info`` has the weighted terms ``reward_imitation``,
    ``reward_goal``, ``reward_effort`` (they sum to the reward) and the raw ``imitation``, ``goal``,
    ``effort``, ``mse_pos``, ``mse_vel``, plus ``phase``, ``time``, ``pelvis_height`` and ``sim_unstable``.

    ## Starting state
    ``init='default'``: OpenSim's default pose, lowered so the foot spheres touch the ground, at rest, phase 0.
    ``init='reference'``: the reference cycle at a uniformly random phase, with its velocities (reference state
    initialisation), feet on the ground. Every muscle starts at activation ``init_activation`` (default 0).
    ``reset_noise_scale`` adds uniform noise to the rotational coordinates
    and their speeds. ``init_phase`` fixes the phase of every reset (a start protocol: one phase, perturbed by
    the reset noise), ``reset(options={"phase": p})`` the phase of one.

    ## Episode end
    Terminated when the pelvis origin is below ``min_pelvis_height`` (0.6 m), or, with ``max_tracking_rmse``
    set, when the RMS position error of the tracked coordinates exceeds it (rad; early termination).
    Truncated by gymnasium's ``TimeLimit`` after ``max_episode_steps`` (registered default 1000 = 10 s;
    ``gymnasium.make(id, max_episode_steps=N)`` changes it), or at once with ``info["sim_unstable"] = True``
    if the physics blows up (MuJoCo's bad qpos / qvel / qacc warnings), so a training run does not crash.

    ## Version history
    - v4 (``Walk3D-v4``, ``Walk2D-v4``; ``physics='thelen_v4'``): v3's physics (v2's in 2-D) with two changes.
      The path correction's moment has OpenSim's sign: v2's stepper applied ``F_T (r - dr)`` where OpenSim's
      moment arm is ``r + dr``, so the knee muscles' knee moment was off by ``2 F_T dr`` (at activation 0.5:
      -5 % at 11 deg of flexion, +17 % at 46 deg, -42 % at 86 deg; ``tests/model/test_paths.py`` checks both
      signs against OpenSim's tables). And the 10
      path movers (coupled joints carrying moving and conditional path points) are gone: each point is fixed
      where its coordinate is 0 and OpenSim's path tables for the knee muscles and iliopsoas carry the difference
      (nv 24 -> 14 in 3-D), which makes ``env.step`` faster (``benchmarks/bench_env.py``). Same observation
      layout, action, reward and episodes as v3 (v2 in 2-D); the reflex walkers of v3 / v2 do not carry over.
    - v3 (3-D only): v2 with torsional friction at the foot spheres (``foot_torsional_friction=0.016`` m,
      ``condim`` 4: (2/3) mu a for a 3 cm contact patch at mu = 0.8), so a foot on one sphere resists turning
      about the vertical. Same observation layout, action, reward and episodes as v2.
    - v2: OpenSim's Thelen2003 muscles (``physics='thelen'``): elastic tendons, exact activation dynamics; the
      fibre read-outs are the fibre state. Same observation layout, action, reward and episodes as v1.
    - v1: musclewalk's physics (``physics='musclewalk'``): discrete integrator with the muscles' damping and
      stiffness on the joints. Same observation, action, reward and episodes as v0.
    - v0: first version: the MJCF's own MuJoCo muscles under ``implicitfast`` (``physics='mujoco'``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}
    #: The per-step ``info`` terms training logs (TensorBoard ``reward_terms/<name>``, Monitor ``ep_<name>``).
    LOGGED_TERMS: tuple[str, ...] = ("reward_imitation", "reward_goal", "reward_effort", "imitation", "goal",
                                     "effort", "mse_pos", "mse_vel", "sim_unstable")

    def __init__(self, config: WalkConfig | None = None, render_mode: str | None = None, **kwargs: Any) -> None:
        if config is not None and kwargs:
            raise TypeError("pass either a WalkConfig or keyword fields, not both")
        self.config = config if config is not None else WalkConfig.from_kwargs(**kwargs)
        cfg = self.config
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        try:
            model = instrument(wearer_spec(cfg)).compile()
            self.physics = WalkPhysics(model, physics=cfg.physics)
        except (KeyError, ValueError, IndexError, StopIteration) as exc:
            if cfg.model in MODELS:
                raise
            raise ValueError(f"model {cfg.model}: not a gait14dof22musc model musclewalk can walk (build one with "
                             f"`musclewalk model build`): {type(exc).__name__}: {exc}") from exc
        ts = float(model.opt.timestep)
        n = round(cfg.control_dt / ts)
        if n < 1 or abs(n * ts - cfg.control_dt) > 1e-9:
            raise ValueError(f"control_dt {cfg.control_dt} s is not a multiple of the timestep {ts} s")
        self.n_substeps = n
        self.dt = n * ts
        self.reference = load_reference(cfg.reference)
        if cfg.reference not in ("overground", "treadmill"):  # a user's file: check its units against the model
            check_reference_ranges(self.reference, opensim_ranges(cfg.model), cfg.reference)
        self.target_velocity = (self.reference.forward_speed if cfg.target_velocity is None
                                else float(cfg.target_velocity))
        p = self.physics
        free = set(p.free_coordinates)
        unknown = [c for c in cfg.imitation_coordinates if c not in p.coordinates]
        if unknown:
            raise ValueError(f"imitation_coordinates {unknown} are not coordinates of {cfg.model!r}")
        self.tracked_coordinates = tuple(c for c in cfg.imitation_coordinates if c in free)
        L = p.layout
        self._track_pos = np.array([L.index("joint_pos", c) for c in self.tracked_coordinates], dtype=np.intp)
        self._track_vel = np.array([L.index("joint_vel", c) for c in self.tracked_coordinates], dtype=np.intp)
        self._act_range = (L["muscle_activation"].start, L["muscle_activation"].stop)
        self._pelvis_y = L.index("body_pos", "pelvis.y")  # absolute: only x and z are pelvis-relative
        self._track_ref = np.array([self.reference.index(c) for c in self.tracked_coordinates], dtype=np.intp)
        self._vx = L.index("joint_vel", "pelvis_tx")
        self._vz = L.index("joint_vel", "pelvis_tz")
        self.muscles = p.muscles
        self.observation_layout: ObservationLayout = with_phase(p.layout) if cfg.phase_observation else p.layout
        self.observation_structure = self.observation_layout.structure()
        nu = model.nu
        self._action_shape = (nu,)
        self.action_space = spaces.Box(0.0, 1.0, (nu,), np.float32)
        self._obs_size = self.observation_layout.size
        self.observation_space = spaces.Box(-np.inf, np.inf, (self._obs_size,), np.float32)
        self._ref_pos = np.zeros((_REFERENCE_CHUNK, len(self.tracked_coordinates)))
        self._ref_vel = np.zeros_like(self._ref_pos)
        self._phase0 = 0.0
        self._steps = 0
        self._last_obs = np.zeros(self._obs_size, dtype=np.float32)
        self._renderer: BodyRenderer | None = None  # created by the first render()
        self._assist: tuple[NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray] | None = None
        self._assist_names = tuple(FRONTAL_ASSIST_GAINS)
        self._assist_target = np.zeros(len(self._assist_names))
        if cfg.frontal_assist > 0:
            missing = [c for c in FRONTAL_ASSIST_GAINS if c not in free]
            if missing:
                raise ValueError(f"frontal_assist needs the 3-D model's frontal coordinates; {cfg.model!r} locks "
                                 f"{missing}")
            names = self._assist_names
            gains = np.array([FRONTAL_ASSIST_GAINS[c] for c in names])
            self._assist = (np.array([p.coordinates.index(c) for c in names], dtype=np.intp),
                            np.array([model.joint(c).dofadr[0] for c in names], dtype=np.intp), gains[:, 0],
                            gains[:, 1])

    # -- gymnasium API ---------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        cfg, p = self.config, self.physics
        options = options or {}
        if "phase" in options:
            phase = float(options["phase"]) % 1.0
        elif cfg.init == "reference" and cfg.init_phase is not None:
            phase = cfg.init_phase  # as options={"phase": init_phase}: no draw, the same start for the same seed
        else:
            phase = float(self.np_random.uniform()) if cfg.init == "reference" else 0.0
        self._phase0 = phase
        m = p.model
        qpos, qvel = m.qpos0.copy(), np.zeros(m.nv)
        if cfg.init == "reference":
            pos, vel = self.reference.sample(phase)
            for k, name in enumerate(self.reference.coordinate_names):
                if name in p.free_coordinates and name not in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
                    qpos[m.joint(name).qposadr[0]] = pos[k]
                if name in p.free_coordinates and name != "pelvis_ty":
                    qvel[m.joint(name).dofadr[0]] = vel[k]
        if cfg.reset_noise_scale > 0:
            s = cfg.reset_noise_scale
            for name in p.free_coordinates:
                if m.jnt_type[m.joint(name).id] == mujoco.mjtJoint.mjJNT_HINGE:
                    qpos[m.joint(name).qposadr[0]] += self.np_random.uniform(-s, s)
                    qvel[m.joint(name).dofadr[0]] += self.np_random.uniform(-s, s)
        p.reset(qpos, qvel, activation=cfg.init_activation, clearance=0.0)
        t = np.arange(_REFERENCE_CHUNK) * self.dt  # extended on demand (reference_state)
        ref_pos, ref_vel = self.reference.sample(phase + t / self.reference.cycle_duration, cumulative=True)
        self._ref_pos = ref_pos[:, self._track_ref]
        self._ref_vel = ref_vel[:, self._track_ref]
        self._steps = 0
        if self._assist is not None:
            self._assist_target = assist_targets(self._assist_names, p.coordinate_values()[self._assist[0]])
        obs = self._observation(p.observation(cfg.absolute_positions))
        self._last_obs = obs
        return obs, {"phase": phase, "time": 0.0, "pelvis_height": p.pelvis_height()}

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        a = action if isinstance(action, np.ndarray) and action.dtype.char in "fd" else np.asarray(action, np.float64)
        if a.shape != self._action_shape:
            raise ValueError(f"action must have shape {self._action_shape} (one excitation per muscle), "
                             f"got {a.shape}")
        p = self.physics
        if self._assist is not None:
            idx, dofs, kp, kd = self._assist
            p.set_external_at(dofs, assist_forces(p.coordinate_values()[idx], p.coordinate_speeds()[idx],
                                                  self._assist_target, kp, kd, self.config.frontal_assist))
        blew_up = p.step(a, self.n_substeps)
        self._steps += 1
        obs64 = p.observation(self.config.absolute_positions)
        obs = self._observation(obs64)
        if blew_up or not math.isfinite(np.dot(obs64, obs64)):
            info = {"sim_unstable": True, "time": self._steps * self.dt, "phase": self._phase(),
                    "reward_imitation": 0.0, "reward_goal": 0.0, "reward_effort": 0.0}
            return self._last_obs.copy(), 0.0, False, True, info
        self._last_obs = obs
        reward, info = self.reward_terms(obs64)
        cfg = self.config
        terminated = info["pelvis_height"] < cfg.min_pelvis_height
        if cfg.max_tracking_rmse is not None and info["mse_pos"] > cfg.max_tracking_rmse ** 2:
            terminated = True
        return obs, reward, terminated, False, info

    def render(self) -> NDArray[np.uint8] | None:
        """With ``render_mode='rgb_array'``: the current state, 480 x 640 RGB (uint8), with bone meshes and
        muscles coloured by activation, from a camera that follows the body from the right
        (:class:`musclewalk.model.visuals.BodyRenderer`, its own copy of the model: the physics is only read)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from musclewalk.model.visuals import BodyRenderer

            self._renderer = BodyRenderer(resolve_model(self.config.model), width=640, height=480,
                                          physics=self.config.physics)
        return self._renderer.render(self.physics.model, self.physics.data)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- task --------------------------------------------------------------------------------------------
    def _observation(self, obs64: FloatArray) -> NDArray[np.float32]:
        """The env's float32 observation from the physics' float64 one (shape ``(296,)``): a copy, with the
        phase block appended when ``phase_observation``."""
        if not self.config.phase_observation:
            return obs64.astype(np.float32)
        out = np.empty(self._obs_size, dtype=np.float32)
        n = obs64.shape[0]
        out[:n] = obs64
        angle = 2.0 * math.pi * self._phase()
        out[n] = math.sin(angle)
        out[n + 1] = math.cos(angle)
        return out

    def _phase(self) -> float:
        return (self._phase0 + self._steps * self.dt / self.reference.cycle_duration) % 1.0

    def reward_terms(self, obs: FloatArray) -> tuple[float, dict[str, Any]]:
        """Reward and its terms (the step's ``info``) for the float64 observation ``obs`` (shape ``(296,)``,
        ``env.physics.observation()``) against the reference at the current step."""
        cfg, k = self.config, self._steps
        ref_pos, ref_vel = self.reference_state(k)
        mse_pos, mse_vel, eff = tracking_errors(obs, self._track_pos, ref_pos, self._track_vel, ref_vel,
                                                *self._act_range)
        imitation = imitation_reward(mse_pos, mse_vel, cfg.position_weight, cfg.velocity_weight,
                                     cfg.position_scale, cfg.velocity_scale)
        goal = goal_reward(float(obs[self._vx]), float(obs[self._vz]), self.target_velocity, cfg.goal_scale)
        r_imit = cfg.imitation_weight * imitation
        r_goal = cfg.goal_weight * goal
        r_eff = -cfg.effort_weight * eff
        info = {"reward_imitation": r_imit, "reward_goal": r_goal, "reward_effort": r_eff,
                "imitation": imitation, "goal": goal, "effort": eff, "mse_pos": mse_pos, "mse_vel": mse_vel,
                "phase": self._phase(), "time": k * self.dt, "pelvis_height": float(obs[self._pelvis_y]),
                "sim_unstable": False}
        return r_imit + r_goal + r_eff, info

    # -- helpers for users ---------------------------------------------------------------------------------
    def reference_state(self, step: int | None = None) -> tuple[FloatArray, FloatArray]:
        """Reference positions and velocities of ``tracked_coordinates`` at episode step ``step`` (default: now),
        shapes ``(n_tracked,)``, read-only; rad and rad/s."""
        k = self._steps if step is None else step
        if k >= len(self._ref_pos):  # a longer episode than the default: extend the table (doubling)
            t = np.arange(len(self._ref_pos), 2 * max(k, len(self._ref_pos))) * self.dt
            pos, vel = self.reference.sample(self._phase0 + t / self.reference.cycle_duration, cumulative=True)
            self._ref_pos = np.vstack([self._ref_pos, pos[:, self._track_ref]])
            self._ref_vel = np.vstack([self._ref_vel, vel[:, self._track_ref]])
        return self._ref_pos[k], self._ref_vel[k]
