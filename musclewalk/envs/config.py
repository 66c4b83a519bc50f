"""The walking task's one typed configuration: the single source of its defaults (and of the CLI's help)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from musclewalk.configs import check_finite_nonnegative, dataclass_from_dict, is_cycle_fraction
from musclewalk.model.stepping import PHYSICS

#: Coordinates the imitation reward tracks (the study's): knees, hip flexion and adduction, ankles, pelvis
#: rotation, tilt and list. Coordinates a model locks (the planar one) are left out automatically.
IMITATION_COORDINATES: tuple[str, ...] = (
    "knee_angle_r", "knee_angle_l", "hip_flexion_r", "hip_flexion_l", "hip_adduction_r", "hip_adduction_l",
    "ankle_angle_r", "ankle_angle_l", "pelvis_rotation", "pelvis_tilt", "pelvis_list",
)


#: Default episode length (steps of ``control_dt``: 10 s). Truncation is gymnasium's ``TimeLimit``, which
#: ``gymnasium.make(id, max_episode_steps=N)`` configures (make takes that keyword itself, so it is no
#: :class:`WalkConfig` field).
MAX_EPISODE_STEPS = 1000


@dataclass(frozen=True)
class WalkConfig:
    """Configuration of ``musclewalk/Walk3D-v1`` and ``musclewalk/Walk2D-v1`` (SI units, rad).

    Every field can be passed to ``gymnasium.make(id, **fields)``.
    """

    model: str = field(default="gait14dof22musc", metadata={"help": "model name (assets) or MJCF path"})
    reference: str = field(default="overground", metadata={
        "help": "reference motion: 'overground', 'treadmill' or a .mot path in gait14dof22musc coordinates"})
    physics: str = field(default="musclewalk", metadata={
        "help": "'thelen_v4' (v4): 'thelen' with the path correction's moments in OpenSim's sign and OpenSim's "
                "path tables instead of the path movers; 'thelen' (v2): OpenSim's Thelen2003 muscles with elastic "
                "tendons and exact activation on musclewalk's stepping; 'musclewalk' (v1): discrete integrator with "
                "the rigid-tendon muscles' force-velocity damping on the joints; 'mujoco' (v0): the MJCF as built, "
                "MuJoCo's muscles under implicitfast (feet sink up to 18 mm)"})
    control_dt: float = field(default=0.01, metadata={"help": "s an action is held (a multiple of the timestep)"})
    min_pelvis_height: float = field(default=0.6, metadata={"help": "terminate when the pelvis origin is lower (m)"})
    init: str = field(default="default", metadata={
        "help": "'default': OpenSim default pose, feet on the ground; 'reference': reference at a random phase"})
    init_phase: float | None = field(default=None, metadata={
        "help": "with init='reference': the reference phase (cycles, [0, 1)) every reset starts at, as "
                "reset(options={'phase': p}) does for one (with reset_noise_scale: perturbed starts of one phase); "
                "None: a uniformly random phase"})
    init_activation: float = field(default=0.0, metadata={
        "help": "every muscle's activation at reset (0..1; the fibres start in equilibrium with it where tendons "
                "are elastic). A reflex controller's positive force feedback needs > 0 to start (e.g. 0.05)"})
    reset_noise_scale: float = field(default=0.0, metadata={
        "help": "uniform noise (+-, rad and rad/s) added to the free rotational coordinates at reset"})
    absolute_positions: bool = field(default=False, metadata={
        "help": "ground-frame horizontal positions instead of pelvis-relative ones"})
    phase_observation: bool = field(default=False, metadata={
        "help": "append the reference phase as (sin, cos) of 2 pi phase to the observation (block 'phase', "
                "296 -> 298 dims): the imitation reward depends on it"})
    max_tracking_rmse: float | None = field(default=None, metadata={
        "help": "terminate when the RMS error of the tracked coordinates' positions exceeds this (rad; "
                "None: never; early termination as in DeepMimic)"})
    target_velocity: float | None = field(default=None, metadata={
        "help": "target forward pelvis velocity (m/s); None: the reference's forward speed"})
    impairment: str | None = field(default=None, metadata={
        "help": "the wearer's impairment: a profile of musclewalk.model.impairments (stroke_r, stroke_l, elderly, "
                "slow_activation) or a JSON profile file; None: healthy"})
    device: str | None = field(default=None, metadata={
        "help": "an exoskeleton worn (musclewalk.model.devices: hip, ankle, hip_knee, hip_knee_ankle): adds its "
                "cuffs' mass; its torques are applied by the ExoWalk envs (here it is unpowered); None: none"})
    foot_torsional_friction: float = field(default=0.0, metadata={
        "help": "torsional friction of each foot contact sphere (m: the largest torque about the contact normal "
                "per newton of normal force, (2/3) mu a for a contact patch of radius a under uniform pressure); "
                "0: none, MuJoCo condim 3, a foot on one sphere pivots freely (v2 and earlier)"})
    physics_timestep: float | None = field(default=None, metadata={
        "help": "physics step (s; control_dt must be a multiple of it); None: the model's, 0.005. 0.0025 keeps the "
                "feet within 10 mm of the ground while walking (a loaded sphere that leaves the ground for one step "
                "lets the muscles slam the foot in), at about 0.6x the speed (benchmarks/probe_contact_substeps.py)"})
    frontal_assist: float = field(default=0.0, metadata={
        "help": "training aid (3-D): strength of a virtual spring-damper holding the pelvis level and on heading and "
                "the hips unadducted (musclewalk.envs.assist; 1: nearly planar); 0: none, as in every registered env"})
    imitation_coordinates: tuple[str, ...] = field(default=IMITATION_COORDINATES, metadata={
        "help": "coordinates the imitation reward tracks"})
    imitation_weight: float = 0.6
    goal_weight: float = 0.4
    effort_weight: float = 0.0
    position_weight: float = 0.75
    velocity_weight: float = 0.25
    position_scale: float = 2.0
    velocity_scale: float = 0.1
    goal_scale: float = 8.0

    def __post_init__(self) -> None:
        if self.init not in ("default", "reference"):
            raise ValueError(f"init must be 'default' or 'reference', got {self.init!r}")
        if self.physics not in PHYSICS:
            raise ValueError(f"physics must be {' or '.join(map(repr, PHYSICS))}, got {self.physics!r}")
        if self.init_phase is not None and not is_cycle_fraction(self.init_phase):
            raise ValueError(f"init_phase must be in [0, 1) cycles or None, got {self.init_phase!r}")
        if not (math.isfinite(self.init_activation) and 0.0 <= self.init_activation <= 1.0):
            raise ValueError(f"init_activation must be in [0, 1], got {self.init_activation!r}")
        if self.max_tracking_rmse is not None and not (math.isfinite(self.max_tracking_rmse)
                                                       and self.max_tracking_rmse > 0):
            raise ValueError(f"max_tracking_rmse must be > 0 rad or None, got {self.max_tracking_rmse!r}")
        if not (self.control_dt > 0 and math.isfinite(self.control_dt)):
            raise ValueError(f"control_dt must be > 0 s, got {self.control_dt!r}")
        if self.physics_timestep is not None and not (math.isfinite(self.physics_timestep)
                                                      and 0 < self.physics_timestep <= self.control_dt):
            raise ValueError(f"physics_timestep must be in (0, control_dt {self.control_dt}] s or None, got "
                             f"{self.physics_timestep!r}")
        check_finite_nonnegative(self, ("imitation_weight", "goal_weight", "effort_weight", "position_weight",
                                        "velocity_weight", "position_scale", "velocity_scale", "goal_scale",
                                        "reset_noise_scale", "foot_torsional_friction", "frontal_assist"))
        object.__setattr__(self, "imitation_coordinates", tuple(self.imitation_coordinates))
        if self.impairment is not None:
            from musclewalk.model.impairments import load_impairment

            load_impairment(self.impairment)  # a bad name or file fails here, naming it
        if self.device is not None:
            from musclewalk.model.devices import load_device

            load_device(self.device)

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> WalkConfig:
        """Build from keyword arguments (:func:`musclewalk.configs.dataclass_from_dict`): an unknown one is a
        TypeError naming it and the valid fields; the checks' own errors pass through unchanged."""
        return dataclass_from_dict(cls, kwargs, error=TypeError)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["imitation_coordinates"] = list(self.imitation_coordinates)
        return d
