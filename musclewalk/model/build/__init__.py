"""Build an MJCF model (via ``mujoco.MjSpec``) from a parsed OpenSim model, in stages.

The world keeps OpenSim's frame: y is up, gravity is (0, -9.80665, 0) m/s^2, x points forward. Every OpenSim
body becomes a MuJoCo body whose frame is the OpenSim body frame, so positions, path points and inertias carry
over unchanged. Lengths in m, angles in rad, masses in kg, times in s. The stages, one job each:

* :mod:`~musclewalk.model.build.options`: :class:`BuildOptions`, :class:`BuildError`, the per-muscle numerics'
  names (:data:`MUSCLE_PARAMETERS`, :data:`THELEN_PARAMETERS`).
* :mod:`~musclewalk.model.build.geometry`: frames and rotations (MuJoCo's quaternion helpers).
* :mod:`~musclewalk.model.build.rounding`: the 10-significant-digit rounding of every written number, so that
  rebuilt files are byte-identical across machines, except the fitted MuJoCo muscle curves (``gainprm`` /
  ``biasprm``), whose least-squares fit moves with the machine's floating point.
* :mod:`~musclewalk.model.build.compare`: :func:`~musclewalk.model.build.compare.mjcf_differences`, a rebuilt
  MJCF against the committed one: every line the same, the fitted curves' forces within a tolerance.
* :mod:`~musclewalk.model.build.fitting`: least-squares fits of OpenSim functions (:func:`fit_coupling`,
  :func:`fit_pivot`, :func:`fit_circle`).
* :mod:`~musclewalk.model.build.joints`: what a CustomJoint becomes. Slide joints for the translation axes
  first (OpenSim expresses them in the parent frame), then hinge joints for the rotation axes in order
  (body-fixed sequence, as OpenSim composes them), named after their OpenSim coordinate. Locked coordinates
  get no joint: their value is folded into the body frame (a leading rotation) or must be zero. Unclamped
  coordinates are unlimited, as in OpenSim. Translations that are functions of the joint's only free rotation
  (the knee's SimmSplines) are folded into the hinge: it turns about a fixed pivot fitted to them
  (``coupled_translations="pivot"``, no extra degree of freedom; :func:`fit_pivot`). Otherwise (``"slides"``)
  each becomes a slide joint ``<coordinate>_<axis name>`` coupled to the coordinate by a joint equality
  (quartic fit of the spline).
* :mod:`~musclewalk.model.build.points`: what a MovingPathPoint becomes: a massless child body (named after the
  point) carrying a site. If it moves in a plane with one coordinate (``moving_points="hinge"``), the body
  turns about a hinge ``<point>_angle`` at the centre of the circle fitted to the path, the angle coupled to
  the coordinate; otherwise slide joints coupled the same way move it. On a pivoted body the path is fitted
  through the pivot approximation, so the error of the pivot does not reach these points. The joints get
  armature so the coupling stays well conditioned (hinges ``armature * radius^2``, the same effective mass at
  the site); the inertia this adds to the knee is ``armature * (d site / dq)^2``, up to about 3e-3 kg m^2 per
  point near full extension.
* :mod:`~musclewalk.model.build.conditional`: what a ConditionalPathPoint becomes, and the fits that compile
  the emitted spec. ``"retract"``: a moving site coupled to its coordinate that sits on the OpenSim point where
  the condition holds and retracts onto the straight line between its neighbours where it does not (fitted at
  the default pose of the other coordinates). Where that line runs past the far neighbour, a fixed site
  (``"always"``) or no site (``"never"``) reproduces OpenSim better; ``conditional_points="auto"`` (the
  default) scores the three against OpenSim's switching path over the coordinate's range and takes the best
  for each point. ``"retract"``, ``"always"``, ``"never"`` and ``"default_pose"`` (a fixed site if the
  condition holds at the default pose) force one rule for all points.
* :mod:`~musclewalk.model.build.emit`: the MjSpec emitter (world and options, bodies and joints, visuals,
  contacts, muscles, couplings, coordinate-limit springs, metadata). Thelen2003Muscle: a MuJoCo muscle
  actuator on a spatial tendon through the path sites, with activation dynamics from the file and force curves
  fitted by :func:`musclewalk.model.muscle.fit_mujoco_muscle`. ContactSphere / ContactHalfSpace +
  HuntCrossleyForce: sphere geoms against a plane, friction from the file, soft-contact parameters from
  :class:`BuildOptions`. CoordinateLimitForce: a fixed tendon on the coordinate with a dead-band spring (zero
  inside the limits, the file's stiffness beyond them).
* :mod:`~musclewalk.model.build.pipeline`: :func:`build_spec`, :func:`build_xml`, :func:`write_xml`,
  :func:`conditional_point_choices`.

:mod:`musclewalk.model.mjcf_build` is the former single-module home of these names, kept for compatibility.
"""

from musclewalk.model.build.fitting import fit_circle, fit_coupling, fit_pivot
from musclewalk.model.build.geometry import euler_xyz_body_fixed_quat
from musclewalk.model.build.options import (
    MUSCLE_PARAMETERS,
    MUSCLE_PARAMETERS_PREFIX,
    THELEN_PARAMETERS,
    THELEN_PARAMETERS_PREFIX,
    BuildError,
    BuildOptions,
    integrator_enum,
)
from musclewalk.model.build.pipeline import (
    build_spec,
    build_xml,
    conditional_point_choices,
    conditional_point_scores,
    write_xml,
)

__all__ = [
    "MUSCLE_PARAMETERS",
    "MUSCLE_PARAMETERS_PREFIX",
    "THELEN_PARAMETERS",
    "THELEN_PARAMETERS_PREFIX",
    "BuildError",
    "BuildOptions",
    "build_spec",
    "build_xml",
    "conditional_point_choices",
    "conditional_point_scores",
    "euler_xyz_body_fixed_quat",
    "fit_circle",
    "fit_coupling",
    "fit_pivot",
    "integrator_enum",
    "write_xml",
]
