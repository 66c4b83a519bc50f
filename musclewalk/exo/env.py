"""The exoskeleton task: a policy sets an exoskeleton's joint torques while an (impaired) wearer walks with its
own controller (``musclewalk/ExoWalk2D-v0``, ``musclewalk/ExoWalk3D-v0``).

The wearer's model, reference and gait read-outs are a :class:`~musclewalk.envs.walk.WalkEnv` (``self.walk``),
built with the impairment and the device's cuffs; the wearer's controller (:mod:`musclewalk.exo.wearer`) sets
its muscle excitations every step; the device (:mod:`musclewalk.model.devices`) adds its torques through
:meth:`musclewalk.envs.physics.WalkPhysics.set_external`. Reward terms: :mod:`musclewalk.exo.rewards`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from musclewalk.configs import check_finite_nonnegative, reject_unknown_keys
from musclewalk.envs.config import WalkConfig
from musclewalk.envs.layout import Block, ObservationLayout
from musclewalk.envs.task_view import WalkTaskView, checked_action
from musclewalk.envs.walk import WalkEnv
from musclewalk.exo.rewards import StepTimer, joint_power, participation_reward, torque_cost, total_exo_reward
from musclewalk.exo.wearer import healthy_effort, make_wearer, split_wearer, wearer_env_defaults
from musclewalk.model.devices import ExoDevice, device_dofs, load_device, rate_limited

FloatArray = NDArray[np.float64]

#: The wearer's WalkConfig defaults in the exo task (on top of the wearer controller's own env_kwargs).
WEARER_DEFAULTS: dict[str, Any] = {"init": "reference", "impairment": "stroke_r"}


@dataclass(frozen=True)
class ExoConfig:
    """Configuration of ``musclewalk/ExoWalk2D-v0`` / ``ExoWalk3D-v0`` (SI units, rad).

    Every field, and every :class:`~musclewalk.envs.config.WalkConfig` field (they configure the wearer's
    model, reference and episode: ``impairment``, ``target_velocity``, ``phase_observation``, ...), can be
    passed to ``gymnasium.make(id, **fields)``; :meth:`from_kwargs` splits them.
    """

    device: str = field(default="hip_knee_ankle", metadata={
        "help": "the exoskeleton (musclewalk.model.devices: hip, ankle, hip_knee, hip_knee_ankle)"})
    wearer: str = field(default="reflex:reflex_2d_1.25_v2", metadata={
        "help": "the wearer's controller: reflex:NAME (assets/controllers) or reflex:PATH"})
    style_weight: float = field(default=0.5, metadata={"help": "weight of imitating the healthy human gait"})
    goal_weight: float = field(default=0.3, metadata={"help": "weight of walking at the target speed"})
    participation_weight: float = field(default=0.2, metadata={
        "help": "weight of the wearer's own effort, min(1, effort / healthy effort): assist as needed"})
    torque_weight: float = field(default=0.2, metadata={
        "help": "weight of the exo's normalised torque, mean((tau / tau_peak)^2)"})
    effort_weight: float = field(default=0.0, metadata={
        "help": "weight of the wearer's effort over its healthy level, effort / healthy_effort (to assist a "
                "healthy wearer, with participation_weight 0: less effort is more reward)"})
    symmetry_weight: float = field(default=0.5, metadata={
        "help": "weight of the step-time symmetry index of the last two steps (a limp), held between heel strikes"})
    healthy_effort: float | None = field(default=None, metadata={
        "help": "the healthy wearer's mean sum of squared activations per step; None: measured (5 s of the "
                "wearer's controller on the unimpaired model)"})
    walk: WalkConfig = field(default_factory=lambda: WalkConfig(**WEARER_DEFAULTS))

    def __post_init__(self) -> None:
        load_device(self.device)
        split_wearer(self.wearer)
        check_finite_nonnegative(self, ("style_weight", "goal_weight", "participation_weight", "torque_weight",
                                        "symmetry_weight", "effort_weight"))
        if self.healthy_effort is not None and not (math.isfinite(self.healthy_effort) and self.healthy_effort > 0):
            raise ValueError(f"healthy_effort must be > 0 or None, got {self.healthy_effort!r}")
        if self.walk.device != self.device:
            object.__setattr__(self, "walk", replace(self.walk, device=self.device))

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> ExoConfig:
        """Split keyword arguments into ExoConfig and WalkConfig fields (the wearer's: its controller file's
        ``env_kwargs``, then :data:`WEARER_DEFAULTS`, then these), naming any unknown one."""
        own = {f.name for f in dataclasses.fields(cls)} - {"walk"}
        walk_names = {f.name for f in dataclasses.fields(WalkConfig)}
        reject_unknown_keys(kwargs, own | walk_names, "ExoWalk", error=TypeError)
        mine = {k: v for k, v in kwargs.items() if k in own}
        wearer = mine.get("wearer", cls.wearer)
        trained = wearer_env_defaults(wearer)  # names a bad spec
        walk_kw = {**trained, **WEARER_DEFAULTS, **{k: v for k, v in kwargs.items() if k in walk_names}}
        walk_kw["device"] = mine.get("device", cls.device)
        walk = WalkConfig.from_kwargs(**walk_kw)
        if split_wearer(wearer)[0] == "sb3":  # a trained policy walks only the model and physics it was trained on
            for f in ("model", "physics"):
                if f in trained and getattr(walk, f) != trained[f]:
                    raise ValueError(f"wearer {wearer} was trained with {f}={trained[f]!r}; this exo task has "
                                     f"{f}={getattr(walk, f)!r}")
        return cls(**mine, walk=walk)

    def to_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "walk"}
        d["walk"] = self.walk.to_dict()
        return d


def exo_layout(wearer: ObservationLayout, coordinates: tuple[str, ...]) -> ObservationLayout:
    """The wearer's layout followed by the device blocks ``exo_joint_pos`` (rad), ``exo_joint_vel`` (rad/s) and
    ``exo_torque`` (the torques applied in the last step over their peaks, in [-1, 1]), one entry per driven
    coordinate."""
    n, k = wearer.size, len(coordinates)
    blocks = (Block("exo_joint_pos", n, n + k, "rad", coordinates, "driven coordinates' positions"),
              Block("exo_joint_vel", n + k, n + 2 * k, "rad/s", coordinates, "driven coordinates' speeds"),
              Block("exo_torque", n + 2 * k, n + 3 * k, "1", coordinates, "last applied torque / peak torque"))
    return ObservationLayout((*wearer.blocks, *blocks))


class ExoWalkEnv(WalkTaskView, gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Assist an impaired muscle-driven wearer with an exoskeleton (``musclewalk/ExoWalk2D-v0``, ``ExoWalk3D-v0``).

    ## The wearer
    gait14dof22musc (planar for 2-D) with OpenSim's Thelen2003 muscles (the -v2 walking physics), its
    ``impairment`` (default ``stroke_r``: right soleus, gastrocnemius, tibialis anterior at 40 % of max
    isometric force; :mod:`musclewalk.model.impairments`) and the device's cuffs' mass, walks with its own
    controller (``wearer``, default the 2-D reflex walker ``reflex:reflex_2d_1.25_v2``), which reads the
    wearer's 296-dim observation and sets the 22 excitations every control step. Unimpaired, that walker walks
    at about 1.2 m/s; with ``stroke_r`` it slows to about 1.0 m/s or falls, depending on the start.

    ## Action space
    ``Box(-1, 1, (n,), float32)``: the device's torques over their peaks, in the order of ``device.joints``
    (``hip_knee_ankle``: hip_flexion_r, knee_angle_r, ankle_angle_r, then the left side; 60 / 60 / 50 N m).
    Torque ``tau = clip(a, -1, 1) * tau_peak``, moved towards by at most ``rate_limit * dt`` per step
    (2000 N m/s), held over the step and applied on the coordinate's degree of freedom (positive = the
    coordinate's positive direction: hip flexion, knee extension, ankle dorsiflexion).

    ## Observation space
    ``Box(-inf, inf, (296 + 3 n,), float32)`` (``+ 2`` before the device blocks with ``phase_observation``): the
    wearer's observation (:class:`~musclewalk.envs.walk.WalkEnv`'s table), then ``exo_joint_pos`` (rad),
    ``exo_joint_vel`` (rad/s) and ``exo_torque`` (last applied torque / peak), one entry per driven
    coordinate. ``observation_layout`` names every block.

    ## Reward (:mod:`musclewalk.exo.rewards`; weights in :class:`ExoConfig`)
    ``reward = 0.5 style + 0.3 goal + 0.2 participation - 0.2 torque - 0.5 min(symmetry, 1)
    - effort_weight * effort / healthy_effort`` (``effort_weight`` 0 by default: set it, with
    ``participation_weight`` 0, to assist a healthy wearer towards less effort) with ``style`` the imitation term of the
    healthy human reference gait (``0.75 exp(-2 mse_pos) + 0.25 exp(-0.1 mse_vel)``), ``goal =
    exp(-8 (dvx^2 + dvz^2))`` at the target speed, ``participation = min(1, effort / healthy_effort)`` (the
    wearer's sum of squared activations over its healthy mean: assist as needed) and ``torque = mean((tau /
    tau_peak)^2)`` and ``symmetry`` the step-time symmetry index ``2 |T_r - T_l| / (T_r + T_l)`` of the last right
    and left steps (heel strikes detected online from the ground reaction forces; held between strikes, 0 until
    two steps were seen). ``info`` has the weighted terms ``reward_style``, ``reward_goal``,
    ``reward_participation``, ``reward_torque``, ``reward_symmetry``, ``reward_wearer_effort`` (they sum to the
    reward), the raw ``style``, ``effort_ratio``,
    ``goal``, ``participation``, ``torque``, ``symmetry``,
    ``effort``, ``mse_pos``, ``mse_vel``, the exo's ``exo_power_positive`` / ``exo_power_negative`` (W) and the
    wearer's ``phase``, ``time``, ``pelvis_height``, ``sim_unstable``.

    ## Episodes
    As the wearer's :class:`~musclewalk.envs.walk.WalkEnv`: reference start at a random phase (``init``),
    terminated when the pelvis drops below 0.6 m, truncated after 1000 steps (10 s) or on a physics blow-up.

    ## Version history
    - v0: first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}
    #: The info terms training logs (TensorBoard ``reward_terms/<name>``, Monitor ``ep_<name>``).
    LOGGED_TERMS: tuple[str, ...] = (
        "reward_style", "reward_goal", "reward_participation", "reward_torque", "reward_symmetry",
        "reward_wearer_effort", "effort_ratio", "style", "goal",
        "participation", "torque", "symmetry", "effort", "mse_pos", "mse_vel", "exo_power_positive",
        "exo_power_negative", "sim_unstable")

    def __init__(self, config: ExoConfig | None = None, render_mode: str | None = None,
                 wearer_controller: Any = None, **kwargs: Any) -> None:
        if config is not None and kwargs:
            raise TypeError("pass either an ExoConfig or keyword fields, not both")
        self.config = cfg = config if config is not None else ExoConfig.from_kwargs(**kwargs)
        self.walk = WalkEnv(cfg.walk, render_mode=render_mode)
        self.render_mode = render_mode
        self.device: ExoDevice = load_device(cfg.device)
        p = self.walk.physics
        self._dofs = device_dofs(p.model, self.device)
        self._peak = self.device.peak_torque
        self._max_step = None if self.device.rate_limit is None else self.device.rate_limit * self.walk.dt
        #: the wearer's controller: ``wearer_controller`` (any object with ``reset(env, rng)`` and ``act(obs)``,
        #: bound to :attr:`walk`) or the one of ``cfg.wearer``
        self.wearer = wearer_controller if wearer_controller is not None else make_wearer(cfg.wearer)
        if cfg.healthy_effort is not None:
            self.healthy_effort = float(cfg.healthy_effort)
        elif wearer_controller is not None:
            raise ValueError("a wearer_controller object needs an explicit healthy_effort")
        else:
            self.healthy_effort = healthy_effort(cfg.wearer, cfg.walk)
        n = len(self._dofs)
        self.observation_layout = exo_layout(self.walk.observation_layout, self.device.coordinates)
        self.observation_structure = self.observation_layout.structure()
        self.action_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.observation_layout.size,), np.float32)
        self.torque = np.zeros(n)  # N m, applied over the last step
        m = p.model
        self._qadr = m.jnt_qposadr[m.dof_jntid[self._dofs]].astype(np.intp)
        self._obs = np.zeros(self.observation_layout.size, dtype=np.float32)
        self._nw = self.walk.observation_layout.size
        self._wearer_obs = np.zeros(self.walk.observation_layout.size, dtype=np.float32)
        WL = self.walk.observation_layout
        self._grf_y = (WL.index("foot_r_force", "y"), WL.index("foot_l_force", "y"))
        self.steps = StepTimer()

    def joint_speeds(self) -> FloatArray:
        """Speeds of the driven coordinates (rad/s), shape ``(n,)``, device order."""
        return self.walk.physics.data.qvel[self._dofs].copy()

    def joint_positions(self) -> FloatArray:
        """Positions of the driven coordinates (rad), shape ``(n,)``, device order."""
        return self.walk.physics.data.qpos[self._qadr]

    # -- gymnasium API ---------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self.walk.reset(seed=seed, options=options)
        self.wearer.reset(self.walk, self.np_random)
        self.torque[:] = 0.0
        self._wearer_obs = obs
        self.steps.reset()
        return self._observation(obs), info

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        a = checked_action(action, (len(self._dofs),), f"one torque per driven coordinate {self.device.coordinates}")
        command = np.clip(a, -1.0, 1.0) * self._peak
        # between the last torque and the command, so within the limits as both are
        self.torque = rate_limited(self.torque, command, self._max_step)
        self.walk.physics.set_external_at(self._dofs, self.torque)
        excitation = self.wearer.act(self._wearer_obs)
        obs, _, terminated, truncated, winfo = self.walk.step(excitation)
        self._wearer_obs = obs
        out = self._observation(obs)
        cfg = self.config
        if winfo.get("sim_unstable"):
            info = {**winfo, "reward_style": 0.0, "reward_goal": 0.0, "reward_participation": 0.0,
                    "reward_torque": 0.0, "reward_symmetry": 0.0, "reward_wearer_effort": 0.0}
            return out, 0.0, terminated, truncated, info
        style, goal, effort = winfo["imitation"], winfo["goal"], winfo["effort"]
        part = participation_reward(effort, self.healthy_effort)
        tq = torque_cost(self.torque, self._peak)
        self.steps.update(winfo["time"], float(obs[self._grf_y[0]]), float(obs[self._grf_y[1]]))
        sym = self.steps.symmetry
        ratio = effort / self.healthy_effort
        reward = total_exo_reward(style, goal, part, tq, cfg.style_weight, cfg.goal_weight,
                                  cfg.participation_weight, cfg.torque_weight, sym, cfg.symmetry_weight,
                                  ratio, cfg.effort_weight)
        pos, neg = joint_power(self.torque, self.joint_speeds())
        info = {k: v for k, v in winfo.items() if k not in ("reward_imitation", "reward_effort")}
        info.update({"reward_style": cfg.style_weight * style, "reward_goal": cfg.goal_weight * goal,
                     "reward_participation": cfg.participation_weight * part,
                     "reward_torque": -cfg.torque_weight * tq,
                     "reward_symmetry": -cfg.symmetry_weight * min(sym, 1.0), "symmetry": sym,
                     "reward_wearer_effort": -cfg.effort_weight * ratio, "effort_ratio": ratio,
                     "style": style, "participation": part,
                     "torque": tq, "exo_power_positive": pos, "exo_power_negative": neg})
        return out, reward, terminated, truncated, info

    def _observation(self, wearer_obs: NDArray[np.float32]) -> NDArray[np.float32]:
        out, nw, k = self._obs, self._nw, len(self._dofs)
        out[:nw] = wearer_obs
        d = self.walk.physics.data
        out[nw:nw + k] = d.qpos[self._qadr]
        out[nw + k:nw + 2 * k] = d.qvel[self._dofs]
        out[nw + 2 * k:] = self.torque / self._peak
        return out.copy()
