"""A hand-made two-body OpenSim model (no file) for the per-stage tests of :mod:`musclewalk.model.build`.

ground -> thigh by ``hip_j`` at (0, 1, 0) m: a leading rotation about x by the locked ``hip_adduction`` (0.1 rad),
then the free, clamped ``hip`` about z. thigh -> shank by ``knee_j`` at (0, -0.4, 0) m with the joint frame turned
by pi/2 about z and a constant 0.05 m translation along the joint frame's y: the free, unclamped ``knee`` about z.
One Thelen muscle ``m`` from the thigh to the shank; a ground half-space and a heel sphere; a hip limit spring.
"""

from __future__ import annotations

import math

from musclewalk.model.functions import Constant, LinearFunction
from musclewalk.model.osim import (
    THELEN_DEFAULTS,
    Body,
    ContactHalfSpace,
    ContactSphere,
    Coordinate,
    CoordinateLimitForce,
    HuntCrossleyForce,
    Joint,
    Muscle,
    OsimModel,
    PathPoint,
    TransformAxis,
)

X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
IDENTITY = LinearFunction(1.0, 0.0)


def coordinate(name: str, default: float = 0.0, rng: tuple[float, float] = (-1.0, 1.0), clamped: bool = False,
               locked: bool = False, motion_type: str = "rotational") -> Coordinate:
    return Coordinate(name, motion_type, default, 0.0, rng, clamped, locked)


def axis(name: str, direction: tuple[float, float, float], fn: object, *coords: str) -> TransformAxis:
    return TransformAxis(name, tuple(coords), direction, fn)  # type: ignore[arg-type]


def constant_translations(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> tuple[TransformAxis, ...]:
    return (axis("translation1", X, Constant(x)), axis("translation2", Y, Constant(y)),
            axis("translation3", Z, Constant(z)))


def custom_joint(name: str, parent: str, child: str, location: tuple[float, float, float],
                 orientation: tuple[float, float, float], coords: tuple[Coordinate, ...],
                 transform: tuple[TransformAxis, ...]) -> Joint:
    return Joint(name, "CustomJoint", parent, child, location, orientation, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                 coords, transform)


def muscle(name: str, path: tuple[PathPoint, ...]) -> Muscle:
    d = THELEN_DEFAULTS
    return Muscle(name=name, type="Thelen2003Muscle", max_isometric_force=1000.0, optimal_fiber_length=0.1,
                  tendon_slack_length=0.2, pennation_angle_at_optimal=0.0, max_contraction_velocity=10.0,
                  activation_time_constant=d["activation_time_constant"],
                  deactivation_time_constant=d["deactivation_time_constant"],
                  FmaxTendonStrain=d["FmaxTendonStrain"], FmaxMuscleStrain=d["FmaxMuscleStrain"],
                  KshapeActive=d["KshapeActive"], KshapePassive=d["KshapePassive"], Af=d["Af"], Flen=d["Flen"],
                  fv_linear_extrap_threshold=d["fv_linear_extrap_threshold"],
                  minimum_activation=d["minimum_activation"], maximum_pennation_angle=d["maximum_pennation_angle"],
                  min_control=0.0, max_control=1.0, path=path)


def two_body_model() -> OsimModel:
    hip_add = coordinate("hip_adduction", default=0.1, locked=True)
    hip = coordinate("hip", rng=(-1.0, 1.0), clamped=True)
    knee = coordinate("knee", rng=(-2.0, 0.0))
    hip_j = custom_joint("hip_j", "ground", "thigh", (0.0, 1.0, 0.0), (0.0, 0.0, 0.0), (hip_add, hip),
                         (axis("rotation1", X, IDENTITY, "hip_adduction"), axis("rotation2", Z, IDENTITY, "hip"),
                          axis("rotation3", Y, Constant(0.0)), *constant_translations()))
    knee_j = custom_joint("knee_j", "thigh", "shank", (0.0, -0.4, 0.0), (0.0, 0.0, math.pi / 2), (knee,),
                          (axis("rotation1", Z, IDENTITY, "knee"), axis("rotation2", X, Constant(0.0)),
                           axis("rotation3", Y, Constant(0.0)), *constant_translations(y=0.05)))
    bodies = (Body("thigh", 5.0, (0.0, -0.2, 0.0), (0.1, 0.02, 0.1, 0.0, 0.0, 0.0)),
              Body("shank", 3.0, (0.0, -0.2, 0.0), (0.05, 0.01, 0.05, 0.0, 0.0, 0.0)))
    m = muscle("m", (PathPoint("m-P1", "thigh", (0.02, -0.1, 0.0)), PathPoint("m-P2", "shank", (0.02, -0.1, 0.0))))
    geometry = (ContactHalfSpace("platform", "ground", (0.0, 0.0, 0.0), (0.0, 0.0, -math.pi / 2)),
                ContactSphere("heel", "shank", (0.0, -0.4, 0.0), (0.0, 0.0, 0.0), 0.03))
    forces = (HuntCrossleyForce("foot_ground", ("heel", "platform"), 1e6, 1.0, 0.8, 0.6, 0.0, 0.1),)
    limits = (CoordinateLimitForce("HipLimit", "hip", 0.5, 100.0, -0.5, 100.0, 0.1, 0.05),
              CoordinateLimitForce("AddLimit", "hip_adduction", 0.5, 100.0, -0.5, 100.0, 0.1, 0.05))
    return OsimModel(name="two_body", source="hand-made", gravity=(0.0, -9.80665, 0.0), credits="",
                     bodies=bodies, joints=(hip_j, knee_j), muscles=(m,), contact_geometry=geometry,
                     contact_forces=forces, coordinate_limit_forces=limits)
