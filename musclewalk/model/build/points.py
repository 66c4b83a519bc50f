"""MovingPathPoint stage: what a moving path point becomes (a plan; no MjSpec here).

A MovingPathPoint becomes a massless child body (named after the point) of its OpenSim body, carrying the
point's site. Its axes that move over their coordinate's range are either

* one coupled hinge ``<point>_angle`` (``moving_points="hinge"``, when exactly two axes move with one
  coordinate): the body sits at the centre of the circle fitted to the point's path, perpendicular to its
  plane, and the site on the circle; the hinge angle is coupled to the coordinate; armature
  ``mover_armature * radius^2`` (kg m^2), the same effective mass at the site as a slide's; or
* one coupled slide ``<point>_<x|y|z>`` per moving axis, armature ``mover_armature`` (kg).

On a body whose coupled translations were folded into a hinge pivot, the point's path is taken through the
pivot's residual (where the OpenSim point lies relative to the built body), so the pivot's error does not reach
the point. Lengths in m, angles in rad.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.model.build.fitting import (
    Coupling,
    corrected,
    coupling_reference,
    fit_circle,
    fit_coupling,
    is_constant_over,
)
from musclewalk.model.build.options import BuildError, BuildOptions
from musclewalk.model.build.rounding import sig, sigv
from musclewalk.model.functions import Function
from musclewalk.model.osim import Coordinate, MovingPathPoint

FloatArray = NDArray[np.float64]


class MovingAxis(NamedTuple):
    """One axis of a moving point that moves: its name, index (0..2), coordinate, function (coordinate ->
    m in the body frame, pivot-corrected where needed) and the coordinate's reference value (rad or m)."""

    name: str
    index: int  # type: ignore[assignment]  # the field shadows tuple.index
    coordinate: str
    function: Function
    q0: float


class MoverJoint(NamedTuple):
    """A joint of a moving point's body: ``axis`` in that body's frame, ``armature`` in kg or kg m^2."""

    name: str
    type: mujoco.mjtJoint
    axis: list[float]
    armature: float


@dataclass
class MoverPlan:
    """A moving point's massless body ``name`` in ``parent`` at ``body_pos`` (m, parent frame), its site at
    ``site_pos`` (m, body frame), its joints and their couplings."""

    name: str
    parent: str
    body_pos: list[float]
    site_pos: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    joints: list[MoverJoint] = field(default_factory=list)
    couplings: list[Coupling] = field(default_factory=list)


def moving_axes(p: MovingPathPoint, coords: Mapping[str, Coordinate],
                residual: tuple[str, Function] | None = None) -> tuple[list[float], list[MovingAxis]]:
    """The point's location at the reference values of its coordinates (m, body frame) and its axes that
    move over their coordinate's range. ``residual`` is the body's pivot residual (coordinate, function;
    :class:`~musclewalk.model.build.joints.Pivot`), applied to the axes driven by that coordinate."""
    loc: list[float] = []
    axes: list[MovingAxis] = []
    for i, (cname, fn) in enumerate(((p.x_coordinate, p.x_location), (p.y_coordinate, p.y_location),
                                     (p.z_coordinate, p.z_location))):
        if fn is None:
            loc.append(p.location[i])
            continue
        c = coords[cname]
        q0 = coupling_reference(c)
        loc.append(float(fn(q0)))
        if residual is not None and residual[0] == cname:
            fn = corrected(fn, residual[1], i)
        if not is_constant_over(fn, *c.range):
            axes.append(MovingAxis("xyz"[i], i, cname, fn, q0))
    return loc, axes


def plan_mover(p: MovingPathPoint, coords: Mapping[str, Coordinate], options: BuildOptions,
               residual: tuple[str, Function] | None = None) -> MoverPlan:
    """The body, joints and couplings for the moving point ``p`` (see the module docstring).

    Raises:
        BuildError: ``options.moving_points`` is neither ``"hinge"`` nor ``"slides"``.
    """
    loc, axes = moving_axes(p, coords, residual)
    if len(axes) == 2 and axes[0].coordinate == axes[1].coordinate and options.moving_points == "hinge":
        return plan_mover_hinge(p, loc, (axes[0], axes[1]), coords[axes[0].coordinate], options)
    if options.moving_points not in ("hinge", "slides"):
        raise BuildError(f"moving_points must be hinge or slides, got {options.moving_points!r}")
    plan = MoverPlan(p.name, p.body, sigv(loc))
    for ax in axes:
        c = coords[ax.coordinate]
        axis = [0.0, 0.0, 0.0]
        axis[ax.index] = 1.0
        name = f"{p.name}_{ax.name}"
        plan.joints.append(MoverJoint(name, mujoco.mjtJoint.mjJNT_SLIDE, axis, options.mover_armature))
        poly, _ = fit_coupling(ax.function, ax.q0, *c.range, degree=options.coupling_degree)
        plan.couplings.append(Coupling(name, ax.coordinate, poly))
    return plan


def plan_mover_hinge(p: MovingPathPoint, loc: list[float], axes: tuple[MovingAxis, MovingAxis],
                     coordinate: Coordinate, options: BuildOptions) -> MoverPlan:
    """A moving point whose two moving axes follow one coordinate: a massless body at the centre of the circle
    fitted to the point's path over the coordinate's range (400 samples), turning about a hinge perpendicular
    to the path's plane, with the site on the circle at the coordinate's reference value."""
    (_, i, cname, fx, q0), (_, k, _, fy, _) = axes
    qs = np.linspace(*coordinate.range, 400)
    xy = np.stack([fx(qs), fy(qs)], axis=1)
    centre, radius = fit_circle(xy)
    normal = np.zeros(3)
    normal[3 - i - k] = 1.0 if (k - i) % 3 == 1 else -1.0  # e_i x e_k: positive angle turns e_i to e_k
    r = xy - centre
    p0 = np.array([float(fx(q0)), float(fy(q0))]) - centre
    angle = np.unwrap(np.arctan2(p0[0] * r[:, 1] - p0[1] * r[:, 0], r @ p0))
    pos = list(loc)
    pos[i], pos[k] = float(centre[0]), float(centre[1])
    site = [0.0, 0.0, 0.0]
    site[i], site[k] = float(p0[0]), float(p0[1])
    name = f"{p.name}_angle"
    poly, _ = fit_coupling(lambda q: np.interp(q, qs, angle), q0, *coordinate.range,  # type: ignore[arg-type]
                           degree=options.coupling_degree)
    return MoverPlan(p.name, p.body, sigv(pos), site_pos=sigv(site),
                     joints=[MoverJoint(name, mujoco.mjtJoint.mjJNT_HINGE, list(normal),
                                        sig(options.mover_armature * radius**2))],
                     couplings=[Coupling(name, cname, poly)])
