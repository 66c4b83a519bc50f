"""CustomJoint stage: what one OpenSim joint becomes in MuJoCo (a plan; no MjSpec here).

The child body's frame is the OpenSim body frame. Its placement in the parent is the joint frame in the parent
(``location_in_parent``, ``orientation_in_parent``), then:

* rotations (:func:`fold_rotations`): leading constant or locked rotations are folded into the body frame
  (one quaternion); each free rotation is a hinge about its axis, in order (body-fixed sequence, as OpenSim
  composes them), named after its coordinate. A rotation must be the coordinate itself.
* translations (:func:`plan_translations`), expressed in the joint frame (before the folded rotations):
  constant and locked ones become a fixed offset; one that is the coordinate itself a slide with that
  coordinate's name (ref = its default, m); one that is a function of another coordinate either folds into
  the pivot of the joint's only hinge (``coupled_translations="pivot"``, :func:`fit_hinge_pivot`) or becomes
  a slide ``<coordinate>_<axis name>`` coupled to the coordinate by a fitted polynomial (``"slides"``).

Locked coordinates get no joint; their values are recorded (``locked``) for the model's metadata.
Lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from musclewalk.model.build.fitting import (
    Coupling,
    Translation,
    coupling_reference,
    fit_coupling,
    fit_pivot,
    is_identity_linear,
    pivot_residual,
)
from musclewalk.model.build.geometry import IDENTITY_QUAT, axis_angle_quat, quat_conjugate, quat_mul, quat_rotate
from musclewalk.model.build.options import BuildError, BuildOptions
from musclewalk.model.functions import Function
from musclewalk.model.osim import Coordinate, Joint

FloatArray = NDArray[np.float64]


class Hinge(NamedTuple):
    """A hinge for a free rotational coordinate: ``axis`` (unit) in the body frame."""

    name: str
    axis: FloatArray
    coordinate: Coordinate


class Slide(NamedTuple):
    """A slide joint: ``axis`` (unit) in the joint frame (before the folded rotations), ``ref`` in m."""

    name: str
    axis: FloatArray
    ref: float


@dataclass
class Rotations:
    """The rotational part of a joint: ``fold`` (quaternion of the folded leading rotations) and the hinges."""

    fold: FloatArray
    hinges: list[Hinge] = field(default_factory=list)
    #: locked coordinates met (name -> value, rad or m), in the order met
    locked: dict[str, float] = field(default_factory=dict)


@dataclass
class Translations:
    """The translational part of a joint (lengths in m, in the joint frame)."""

    #: the body origin's fixed offset: constant and locked translations, slides at their reference, coupled
    #: translations at their coordinate's reference
    offset: FloatArray
    slides: list[Slide] = field(default_factory=list)
    #: coupled translations of the only hinge's coordinate, to be folded into its pivot (joint-frame axes)
    pivoted: list[Translation] = field(default_factory=list)
    #: couplings of the coupled slides, in slide order
    couplings: list[Coupling] = field(default_factory=list)
    locked: dict[str, float] = field(default_factory=dict)


@dataclass
class Pivot:
    """A hinge pivot fitted to coupled translations (:func:`fit_hinge_pivot`)."""

    #: the pivot in the body frame (m, rounded)
    position: FloatArray
    #: the fit's largest error (m) over the fitted range
    error: float
    #: q (rad) -> offset (m, body frame) of a point fixed in the OpenSim body frame from where the pivoted
    #: body carries it; moving path points on the body are fitted through it
    residual: Function


def _fold_constant(joint: Joint, fold: FloatArray, hinges: list[Hinge], axis: FloatArray, value: float,
                   what: str) -> FloatArray:
    """``fold`` followed by a constant rotation of ``value`` (rad) about ``axis``: allowed before any hinge."""
    if value == 0.0:
        return fold
    if hinges:
        raise BuildError(f"joint {joint.name!r}: {what}")
    return quat_mul(fold, axis_angle_quat(axis, value))


def fold_rotations(joint: Joint, coords: Mapping[str, Coordinate]) -> Rotations:
    """Fold the joint's leading constant and locked rotations into one quaternion; hinge the free ones.

    Raises:
        BuildError: a constant or locked non-zero rotation after a free one, or a rotation that is not the
            coordinate itself.
    """
    out = Rotations(fold=np.array(IDENTITY_QUAT))
    for ax in (a for a in joint.spatial_transform if a.is_rotation):
        axis = np.asarray(ax.axis, dtype=float)
        if not ax.coordinates:
            out.fold = _fold_constant(joint, out.fold, out.hinges, axis, float(ax.function(0.0)),
                                      "constant rotation after a free one")
            continue
        coord = coords[ax.coordinates[0]]
        if coord.locked:
            out.locked[coord.name] = coord.default_value
            out.fold = _fold_constant(joint, out.fold, out.hinges, axis, float(ax.function(coord.default_value)),
                                      f"locked coordinate {coord.name!r} at a non-zero value after a free "
                                      "rotation cannot be folded")
            continue
        if not is_identity_linear(ax.function):
            raise BuildError(f"joint {joint.name!r}: rotation {ax.name} must be the coordinate itself")
        out.hinges.append(Hinge(coord.name, axis, coord))
    return out


def plan_translations(joint: Joint, hinges: list[Hinge], coords: Mapping[str, Coordinate],
                      options: BuildOptions) -> Translations:
    """The joint's translations as an offset, slides (with couplings) and translations for the pivot.

    Raises:
        BuildError: ``options.coupled_translations`` is neither ``"pivot"`` nor ``"slides"``.
    """
    pivot_coord = hinges[0].name if len(hinges) == 1 and options.coupled_translations == "pivot" else None
    if options.coupled_translations not in ("pivot", "slides"):
        raise BuildError(f"coupled_translations must be pivot or slides, got {options.coupled_translations!r}")
    out = Translations(offset=np.zeros(3))
    for ax in (a for a in joint.spatial_transform if not a.is_rotation):
        axis = np.asarray(ax.axis, dtype=float)
        if not ax.coordinates:
            out.offset += axis * float(ax.function(0.0))
            continue
        coord = coords[ax.coordinates[0]]
        if coord.locked:
            out.locked[coord.name] = coord.default_value
            out.offset += axis * float(ax.function(coord.default_value))
            continue
        if is_identity_linear(ax.function):
            out.offset += axis * coord.default_value
            out.slides.append(Slide(coord.name, axis, coord.default_value))
            continue
        q0 = coupling_reference(coord)
        out.offset += axis * float(ax.function(q0))
        if coord.name == pivot_coord:
            out.pivoted.append((axis, ax.function))
            continue
        name = f"{coord.name}_{ax.name}"
        poly, _ = fit_coupling(ax.function, q0, *coord.range, degree=options.coupling_degree)
        out.couplings.append(Coupling(name, coord.name, poly))
        out.slides.append(Slide(name, axis, 0.0))
    return out


def pivot_range(coordinate: Coordinate, options: BuildOptions) -> tuple[float, float]:
    """Where a pivot is fitted (rad): the coordinate's range narrowed by ``options.pivot_range_deg``."""
    lo, hi = coordinate.range
    for prefix, dlo, dhi in options.pivot_range_deg:
        if coordinate.name.startswith(prefix):
            lo, hi = max(lo, math.radians(dlo)), min(hi, math.radians(dhi))
    return lo, hi


def in_body_frame(fold: FloatArray, v: FloatArray) -> FloatArray:
    """A joint-frame vector ``v`` in the body frame: rotated back by the folded rotations ``fold``."""
    return quat_rotate(quat_conjugate(fold), v)


def fit_hinge_pivot(hinge: Hinge, pivoted: list[Translation], fold: FloatArray, options: BuildOptions) -> Pivot:
    """Fit the pivot of ``hinge`` to the coupled translations ``pivoted`` (joint-frame axes) over
    :func:`pivot_range` (:func:`~musclewalk.model.build.fitting.fit_pivot`)."""
    lo, hi = pivot_range(hinge.coordinate, options)
    in_frame = [(in_body_frame(fold, a), fn) for a, fn in pivoted]
    position, err = fit_pivot(in_frame, hinge.axis, lo, hi)
    return Pivot(position, err, pivot_residual(in_frame, hinge.axis, position))


def coordinate_armature(name: str, options: BuildOptions) -> float | None:
    """The armature (kg m^2) ``options.coordinate_armature`` gives the hinge ``name`` (the last matching
    prefix), or None."""
    out = None
    for prefix, armature in options.coordinate_armature:
        if name.startswith(prefix):
            out = armature
    return out
