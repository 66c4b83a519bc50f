"""What the MJCF builder is asked for and the names it writes: :class:`BuildOptions`, :class:`BuildError`,
:func:`integrator_enum` and the per-muscle numerics (:data:`MUSCLE_PARAMETERS`, :data:`THELEN_PARAMETERS`).

No MjSpec is touched here; the other stages read these.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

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
    """Simulation and representation choices. Times in s, masses in kg, angles in the ``*_deg`` fields in
    degrees (everything else in rad)."""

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
