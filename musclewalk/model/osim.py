"""Reader for OpenSim ``.osim`` model files (format 3.x, ``OpenSimDocument Version`` 30000-39999).

The reader turns the XML into frozen dataclasses. Units are SI throughout: metres, kilograms, radians.
``CoordinateLimitForce`` values, which OpenSim stores in degrees for rotational coordinates, are converted
to radians (limits, transition), N m/rad (stiffness) and N m s/rad (damping) here, at the I/O boundary.

Anything the reader does not understand raises :class:`OsimError` naming the element tag, its ``name``
attribute and its line in the file, so that a user can find it. What it reads but builds as something else is an
:class:`OsimWarning` (``warnings.warn``) naming the elements: a ``Millard2012EquilibriumMuscle`` is built as a
``Thelen2003Muscle`` (:data:`APPROXIMATED_MUSCLES`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from musclewalk.model.functions import Constant, Function, LinearFunction, SimmSpline

Vec3 = tuple[float, float, float]


class OsimError(ValueError):
    """An .osim file that cannot be read; the message names the file, element, name and line."""


class OsimWarning(UserWarning):
    """An element of an .osim file that musclewalk reads but builds as something else (the message says what)."""


#: The muscle model musclewalk builds every muscle as.
BUILT_MUSCLE = "Thelen2003Muscle"
#: Muscle classes read and built as :data:`BUILT_MUSCLE`, with a warning (class -> what is lost).
APPROXIMATED_MUSCLES: dict[str, str] = {
    "Millard2012EquilibriumMuscle": "its own force-length, force-velocity and tendon curves (and their parameters) "
                                    "are replaced by Thelen 2003's with the Thelen defaults",
}


@dataclass(frozen=True)
class Body:
    """A rigid body. ``inertia`` is (xx, yy, zz, xy, xz, yz) in kg m^2 about the centre of mass (m)."""

    name: str
    mass: float
    mass_center: Vec3
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class Coordinate:
    """A generalised coordinate. ``range`` and ``default_value`` in rad (rotational) or m (translational)."""

    name: str
    motion_type: str
    default_value: float
    default_speed_value: float
    range: tuple[float, float]
    clamped: bool
    locked: bool


@dataclass(frozen=True)
class TransformAxis:
    """One of the six axes of a CustomJoint SpatialTransform (``rotation1..3``, ``translation1..3``)."""

    name: str
    coordinates: tuple[str, ...]
    axis: Vec3
    function: Function

    @property
    def is_rotation(self) -> bool:
        return self.name.startswith("rotation")


@dataclass(frozen=True)
class Joint:
    """A joint between ``parent_body`` and ``child_body``.

    ``spatial_transform`` holds the six axes of a CustomJoint; for a PinJoint it holds one rotation about
    the joint frame's z axis, for a WeldJoint nothing. Orientations are XYZ body-fixed Euler angles (rad).
    """

    name: str
    type: str
    parent_body: str
    child_body: str
    location_in_parent: Vec3
    orientation_in_parent: Vec3
    location: Vec3
    orientation: Vec3
    coordinates: tuple[Coordinate, ...]
    spatial_transform: tuple[TransformAxis, ...]
    reverse: bool = False


@dataclass(frozen=True)
class PathPoint:
    """A fixed path point (m, in ``body``'s frame)."""

    name: str
    body: str
    location: Vec3


@dataclass(frozen=True)
class ConditionalPathPoint(PathPoint):
    """A path point that is part of the path only while ``coordinate`` lies in ``range`` (rad)."""

    coordinate: str = ""
    range: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class MovingPathPoint(PathPoint):
    """A path point whose x, y, z in ``body``'s frame are functions of a coordinate each."""

    x_coordinate: str = ""
    x_location: Function | None = None
    y_coordinate: str = ""
    y_location: Function | None = None
    z_coordinate: str = ""
    z_location: Function | None = None

    def location_at(self, q: dict[str, float]) -> Vec3:
        """Location (m) for the coordinate values ``q`` (rad or m by coordinate)."""
        out = []
        for i, (coord, fn) in enumerate(
            ((self.x_coordinate, self.x_location), (self.y_coordinate, self.y_location),
             (self.z_coordinate, self.z_location))
        ):
            out.append(float(fn(q[coord])) if fn is not None else self.location[i])
        return (out[0], out[1], out[2])


THELEN_DEFAULTS: dict[str, float] = {
    "FmaxTendonStrain": 0.04,
    "FmaxMuscleStrain": 0.6,
    "KshapeActive": 0.45,
    "KshapePassive": 5.0,
    "Af": 0.25,
    "Flen": 1.4,
    "fv_linear_extrap_threshold": 0.95,
    "minimum_activation": 0.01,
    "maximum_pennation_angle": math.acos(0.1),
    "activation_time_constant": 0.015,
    "deactivation_time_constant": 0.05,
    "max_contraction_velocity": 10.0,
    "pennation_angle_at_optimal": 0.0,
    "min_control": 0.0,
    "max_control": 1.0,
}


@dataclass(frozen=True)
class Muscle:
    """A Hill-type muscle (Thelen2003Muscle or Millard2012EquilibriumMuscle) and its geometry path.

    Forces in N, lengths in m, angles in rad, ``max_contraction_velocity`` in optimal fibre lengths per s,
    time constants in s. Curve-shape parameters follow Thelen (2003); a Millard muscle carries the Thelen
    defaults for them (its own curves are not read).
    """

    name: str
    type: str
    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_angle_at_optimal: float
    max_contraction_velocity: float
    activation_time_constant: float
    deactivation_time_constant: float
    FmaxTendonStrain: float
    FmaxMuscleStrain: float
    KshapeActive: float
    KshapePassive: float
    Af: float
    Flen: float
    fv_linear_extrap_threshold: float
    minimum_activation: float
    maximum_pennation_angle: float
    min_control: float
    max_control: float
    path: tuple[PathPoint, ...]
    defaulted: tuple[str, ...] = ()


@dataclass(frozen=True)
class ContactSphere:
    name: str
    body: str
    location: Vec3
    orientation: Vec3
    radius: float


@dataclass(frozen=True)
class ContactHalfSpace:
    """A half-space; in its own frame the solid is x > 0 and the surface normal is -x... rotated by
    ``orientation`` (XYZ body-fixed, rad). OpenSim's ground plane uses orientation (0, 0, -pi/2)."""

    name: str
    body: str
    location: Vec3
    orientation: Vec3


@dataclass(frozen=True)
class HuntCrossleyForce:
    """Hunt-Crossley contact: stiffness (Pa-like, N/m^2), dissipation (s/m), friction coefficients."""

    name: str
    geometry: tuple[str, ...]
    stiffness: float
    dissipation: float
    static_friction: float
    dynamic_friction: float
    viscous_friction: float
    transition_velocity: float


@dataclass(frozen=True)
class CoordinateLimitForce:
    """Passive joint-limit torque, SI: limits and transition in rad, stiffness N m/rad, damping N m s/rad."""

    name: str
    coordinate: str
    upper_limit: float
    upper_stiffness: float
    lower_limit: float
    lower_stiffness: float
    damping: float
    transition: float


@dataclass(frozen=True)
class OsimModel:
    """A parsed .osim model. ``bodies`` excludes ground; ``joints`` are in tree order (parents first)."""

    name: str
    source: str
    gravity: Vec3
    credits: str
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    muscles: tuple[Muscle, ...]
    contact_geometry: tuple[ContactSphere | ContactHalfSpace, ...]
    contact_forces: tuple[HuntCrossleyForce, ...]
    coordinate_limit_forces: tuple[CoordinateLimitForce, ...]
    extra: dict[str, str] = field(default_factory=dict)

    @property
    def coordinates(self) -> tuple[Coordinate, ...]:
        return tuple(c for j in self.joints for c in j.coordinates)

    def coordinate(self, name: str) -> Coordinate:
        for c in self.coordinates:
            if c.name == name:
                return c
        raise KeyError(f"no coordinate {name!r} in model {self.name!r}")

    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"no body {name!r} in model {self.name!r}")

    @property
    def total_mass(self) -> float:
        return sum(b.mass for b in self.bodies)


# --------------------------------------------------------------------------------------------- parsing


class _Ctx:
    def __init__(self, path: str) -> None:
        self.path = path

    def where(self, el: etree._Element) -> str:
        name = el.get("name")
        label = f"<{el.tag}>" + (f" name={name!r}" if name else "")
        return f"{self.path}:{el.sourceline}: {label}"

    def error(self, el: etree._Element, msg: str) -> OsimError:
        return OsimError(f"{self.where(el)}: {msg}")

    def child(self, el: etree._Element, tag: str) -> etree._Element:
        c = el.find(tag)
        if c is None:
            raise self.error(el, f"missing required element <{tag}>")
        return c

    def text(self, el: etree._Element, tag: str, default: str | None = None) -> str:
        c = el.find(tag)
        if c is None or c.text is None or not c.text.strip():
            if default is not None:
                return default
            raise self.error(el, f"missing required element <{tag}>")
        return c.text.strip()

    def floats(self, el: etree._Element, tag: str, n: int | None = None,
               default: tuple[float, ...] | None = None) -> tuple[float, ...]:
        c = el.find(tag)
        if (c is None or c.text is None or not c.text.strip()) and default is not None:
            return default
        raw = self.text(el, tag)
        try:
            vals = tuple(float(v) for v in raw.split())
        except ValueError:
            raise self.error(c if c is not None else el, f"<{tag}> is not numeric: {raw!r}") from None
        if n is not None and len(vals) != n:
            raise self.error(c if c is not None else el, f"<{tag}> needs {n} numbers, got {len(vals)}")
        if any(not math.isfinite(v) for v in vals):
            raise self.error(c if c is not None else el, f"<{tag}> has a non-finite value: {raw!r}")
        return vals

    def number(self, el: etree._Element, tag: str, default: float | None = None) -> float:
        vals = self.floats(el, tag, 1, None if default is None else (default,))
        return vals[0]

    def flag(self, el: etree._Element, tag: str, default: bool = False) -> bool:
        raw = self.text(el, tag, "true" if default else "false").lower()
        if raw not in ("true", "false", "1", "0"):
            raise self.error(self.child(el, tag), f"<{tag}> must be true or false, got {raw!r}")
        return raw in ("true", "1")

    def vec3(self, el: etree._Element, tag: str, default: Vec3 | None = (0.0, 0.0, 0.0)) -> Vec3:
        v = self.floats(el, tag, 3, default)
        return (v[0], v[1], v[2])


def _elements(container: etree._Element | None) -> list[etree._Element]:
    """Element children of a ``<XSet><objects>...</objects></XSet>`` (comments skipped)."""
    if container is None:
        return []
    objs = container.find("objects")
    if objs is None:
        return []
    return [c for c in objs if isinstance(c.tag, str)]


def _function(ctx: _Ctx, holder: etree._Element) -> Function:
    fns = [c for c in holder if isinstance(c.tag, str)]
    if len(fns) != 1:
        raise ctx.error(holder, f"expected exactly one function inside, found {len(fns)}")
    fn = fns[0]
    if fn.tag == "Constant":
        return Constant(ctx.number(fn, "value"))
    if fn.tag == "LinearFunction":
        coef = ctx.floats(fn, "coefficients", 2)
        return LinearFunction(coef[0], coef[1])
    if fn.tag == "SimmSpline":
        x = ctx.floats(fn, "x")
        y = ctx.floats(fn, "y")
        try:
            return SimmSpline(x, y)
        except ValueError as exc:
            raise ctx.error(fn, str(exc)) from None
    raise ctx.error(fn, "unsupported function type (supported: Constant, LinearFunction, SimmSpline)")


def _coordinate(ctx: _Ctx, el: etree._Element) -> Coordinate:
    motion = ctx.text(el, "motion_type", "rotational")
    if motion not in ("rotational", "translational", "coupled"):
        raise ctx.error(el, f"unknown motion_type {motion!r}")
    rng = ctx.floats(el, "range", 2, (-math.pi, math.pi))
    if rng[0] > rng[1]:
        raise ctx.error(el, f"range minimum {rng[0]} exceeds maximum {rng[1]}")
    return Coordinate(
        name=el.get("name", ""),
        motion_type=motion,
        default_value=ctx.number(el, "default_value", 0.0),
        default_speed_value=ctx.number(el, "default_speed_value", 0.0),
        range=(rng[0], rng[1]),
        clamped=ctx.flag(el, "clamped"),
        locked=ctx.flag(el, "locked"),
    )


def _joint(ctx: _Ctx, el: etree._Element, child_body: str, known_bodies: set[str]) -> Joint:
    if el.tag not in ("CustomJoint", "PinJoint", "WeldJoint"):
        raise ctx.error(el, "unsupported joint type (supported: CustomJoint, PinJoint, WeldJoint)")
    parent = ctx.text(el, "parent_body")
    if parent not in known_bodies:
        raise ctx.error(el, f"parent_body {parent!r} is not a body defined before {child_body!r}")
    coords = tuple(_coordinate(ctx, c) for c in _elements(el.find("CoordinateSet")))
    names = {c.name for c in coords}
    axes: list[TransformAxis] = []
    if el.tag == "CustomJoint":
        st = ctx.child(el, "SpatialTransform")
        for ta in st.findall("TransformAxis"):
            cnames = tuple(ctx.text(ta, "coordinates", "").split())
            for cn in cnames:
                if cn not in names:
                    raise ctx.error(ta, f"coordinate {cn!r} is not in joint {el.get('name')!r}'s CoordinateSet")
            if len(cnames) > 1:
                raise ctx.error(ta, "transform axes driven by more than one coordinate are not supported")
            fn_holder = ta.find("function")
            if fn_holder is None:
                fn: Function = LinearFunction(1.0, 0.0) if cnames else Constant(0.0)
            else:
                fn = _function(ctx, fn_holder)
            axes.append(TransformAxis(ta.get("name", ""), cnames, ctx.vec3(ta, "axis"), fn))
        order = [a.name for a in axes]
        expected = ["rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3"]
        if order != expected:
            raise ctx.error(st, f"SpatialTransform axes must be {expected}, got {order}")
    elif el.tag == "PinJoint":
        if len(coords) != 1:
            raise ctx.error(el, f"a PinJoint needs exactly one coordinate, got {len(coords)}")
        axes.append(TransformAxis("rotation1", (coords[0].name,), (0.0, 0.0, 1.0), LinearFunction(1.0, 0.0)))
    elif coords:
        raise ctx.error(el, "a WeldJoint cannot have coordinates")
    if ctx.flag(el, "reverse"):
        raise ctx.error(el, "reversed joints are not supported")
    return Joint(
        name=el.get("name", ""),
        type=el.tag,
        parent_body=parent,
        child_body=child_body,
        location_in_parent=ctx.vec3(el, "location_in_parent"),
        orientation_in_parent=ctx.vec3(el, "orientation_in_parent"),
        location=ctx.vec3(el, "location"),
        orientation=ctx.vec3(el, "orientation"),
        coordinates=coords,
        spatial_transform=tuple(axes),
    )


def _path_point(ctx: _Ctx, el: etree._Element, bodies: set[str], coords: set[str]) -> PathPoint:
    name = el.get("name", "")
    body = ctx.text(el, "body")
    if body not in bodies:
        raise ctx.error(el, f"body {body!r} does not exist")
    loc = ctx.vec3(el, "location")
    if el.tag == "PathPoint":
        return PathPoint(name, body, loc)
    if el.tag == "ConditionalPathPoint":
        coord = ctx.text(el, "coordinate")
        if coord not in coords:
            raise ctx.error(el, f"coordinate {coord!r} does not exist")
        rng = ctx.floats(el, "range", 2)
        return ConditionalPathPoint(name, body, loc, coordinate=coord, range=(rng[0], rng[1]))
    if el.tag == "MovingPathPoint":
        kw: dict[str, object] = {}
        for ax in "xyz":
            holder = el.find(f"{ax}_location")
            if holder is None:
                continue
            coord = ctx.text(el, f"{ax}_coordinate")
            if coord not in coords:
                raise ctx.error(el, f"{ax}_coordinate {coord!r} does not exist")
            kw[f"{ax}_coordinate"] = coord
            kw[f"{ax}_location"] = _function(ctx, holder)
        return MovingPathPoint(name, body, loc, **kw)  # type: ignore[arg-type]
    raise ctx.error(el, "unsupported path point type (supported: PathPoint, ConditionalPathPoint, "
                        "MovingPathPoint)")


_MUSCLE_FIELDS = ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length")


def _muscle(ctx: _Ctx, el: etree._Element, bodies: set[str], coords: set[str]) -> Muscle:
    gp = ctx.child(el, "GeometryPath")
    pps = ctx.child(gp, "PathPointSet")
    points = tuple(_path_point(ctx, p, bodies, coords) for p in _elements(pps))
    if len(points) < 2:
        raise ctx.error(el, f"a muscle path needs at least 2 points, got {len(points)}")
    wraps = _elements(gp.find("PathWrapSet"))
    if wraps:
        raise ctx.error(wraps[0], "path wrapping is not supported")
    vals: dict[str, float] = {}
    for f in _MUSCLE_FIELDS:
        vals[f] = ctx.number(el, f)
        if vals[f] <= 0:
            raise ctx.error(ctx.child(el, f), f"<{f}> must be positive, got {vals[f]}")
    defaulted = []
    for f, dv in THELEN_DEFAULTS.items():
        c = el.find(f)
        if c is None or c.text is None or not c.text.strip():
            defaulted.append(f)
        vals[f] = ctx.number(el, f, dv)
    return Muscle(name=el.get("name", ""), type=el.tag, path=points, defaulted=tuple(defaulted),
                  **vals)


def _clf(ctx: _Ctx, el: etree._Element, coords: dict[str, Coordinate]) -> CoordinateLimitForce:
    coord = ctx.text(el, "coordinate")
    if coord not in coords:
        raise ctx.error(el, f"coordinate {coord!r} does not exist")
    rot = coords[coord].motion_type == "rotational"
    k = math.pi / 180.0 if rot else 1.0
    return CoordinateLimitForce(
        name=el.get("name", ""),
        coordinate=coord,
        upper_limit=ctx.number(el, "upper_limit") * k,
        upper_stiffness=ctx.number(el, "upper_stiffness") / k,
        lower_limit=ctx.number(el, "lower_limit") * k,
        lower_stiffness=ctx.number(el, "lower_stiffness") / k,
        damping=ctx.number(el, "damping", 0.0) / k,
        transition=ctx.number(el, "transition") * k,
    )


def _hunt_crossley(ctx: _Ctx, el: etree._Element, geoms: set[str]) -> HuntCrossleyForce:
    params = [c for c in el.iter() if isinstance(c.tag, str) and c.tag.endswith("ContactParameters")]
    if len(params) != 1:
        raise ctx.error(el, f"expected one ContactParameters, found {len(params)}")
    p = params[0]
    geometry = tuple(ctx.text(p, "geometry").split())
    for g in geometry:
        if g not in geoms:
            raise ctx.error(p, f"contact geometry {g!r} does not exist")
    return HuntCrossleyForce(
        name=el.get("name", ""),
        geometry=geometry,
        stiffness=ctx.number(p, "stiffness"),
        dissipation=ctx.number(p, "dissipation"),
        static_friction=ctx.number(p, "static_friction"),
        dynamic_friction=ctx.number(p, "dynamic_friction"),
        viscous_friction=ctx.number(p, "viscous_friction", 0.0),
        transition_velocity=ctx.number(el, "transition_velocity", 0.01),
    )


def _parse_document(path: Path, ctx: _Ctx) -> etree._Element:
    """The ``<Model>`` element of an OpenSim 3.x document."""
    parser = etree.XMLParser(remove_comments=True, resolve_entities=False, no_network=True)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise OsimError(f"{path}: cannot read: {exc}") from None
    # OpenSim writes nested class names such as <HuntCrossleyForce::ContactParameters>, which are not
    # valid XML names; rename them in place (line numbers are kept).
    data = data.replace(b"::", b"__")
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise OsimError(f"{path}: malformed XML: {exc}") from None
    if root.tag != "OpenSimDocument":
        raise ctx.error(root, "root element must be <OpenSimDocument>")
    version = root.get("Version", "")
    model = root.find("Model")
    if model is None:
        raise ctx.error(root, "missing <Model>")
    if model.find("JointSet") is not None or not (version.isdigit() and 30000 <= int(version) < 40000):
        raise ctx.error(root, f"only the OpenSim 3.x layout (Version 30000-39999) is supported, got "
                              f"Version={version!r}")
    return model


def _read_bodies(ctx: _Ctx, model: etree._Element) -> tuple[list[Body], list[Joint], set[str]]:
    """The bodies, each one's joint to its parent (tree order) and the body names (``ground`` included)."""
    bodies: list[Body] = []
    joints: list[Joint] = []
    known = {"ground"}
    for bel in _elements(model.find("BodySet")):
        if bel.tag != "Body":
            raise ctx.error(bel, "unsupported body type (supported: Body)")
        name = bel.get("name", "")
        if not name:
            raise ctx.error(bel, "a body needs a name")
        if name in known and name != "ground":
            raise ctx.error(bel, f"duplicate body name {name!r}")
        if name == "ground":
            continue
        inertia = tuple(ctx.number(bel, f"inertia_{a}", 0.0) for a in ("xx", "yy", "zz", "xy", "xz", "yz"))
        mass = ctx.number(bel, "mass")
        if mass < 0:
            raise ctx.error(bel, f"negative mass {mass}")
        bodies.append(Body(name, mass, ctx.vec3(bel, "mass_center"), inertia))  # type: ignore[arg-type]
        jholder = bel.find("Joint")
        jels = [] if jholder is None else [c for c in jholder if isinstance(c.tag, str)]
        if len(jels) != 1:
            raise ctx.error(bel, f"body needs exactly one joint to its parent, found {len(jels)}")
        joints.append(_joint(ctx, jels[0], name, known))
        known.add(name)
    return bodies, joints, known


def _read_contact_geometry(ctx: _Ctx, model: etree._Element,
                           known: set[str]) -> list[ContactSphere | ContactHalfSpace]:
    geoms: list[ContactSphere | ContactHalfSpace] = []
    for gel in _elements(model.find("ContactGeometrySet")):
        body = ctx.text(gel, "body_name")
        if body not in known:
            raise ctx.error(gel, f"body_name {body!r} does not exist")
        loc = ctx.vec3(gel, "location")
        ori = ctx.vec3(gel, "orientation")
        if gel.tag == "ContactSphere":
            r = ctx.number(gel, "radius")
            if r <= 0:
                raise ctx.error(gel, f"radius must be positive, got {r}")
            geoms.append(ContactSphere(gel.get("name", ""), body, loc, ori, r))
        elif gel.tag == "ContactHalfSpace":
            geoms.append(ContactHalfSpace(gel.get("name", ""), body, loc, ori))
        else:
            raise ctx.error(gel, "unsupported contact geometry (supported: ContactSphere, ContactHalfSpace)")
    return geoms


def _read_forces(ctx: _Ctx, model: etree._Element, known: set[str], coord_map: dict[str, Coordinate],
                 geom_names: set[str]
                 ) -> tuple[list[Muscle], list[HuntCrossleyForce], list[CoordinateLimitForce], dict[str, list[str]]]:
    """The enabled forces by kind, and the muscles of an approximated class (``{class: [name (line), ...]}``)."""
    muscles: list[Muscle] = []
    contact_forces: list[HuntCrossleyForce] = []
    clfs: list[CoordinateLimitForce] = []
    approximated: dict[str, list[str]] = {}
    for fel in _elements(model.find("ForceSet")):
        if ctx.flag(fel, "isDisabled"):
            continue
        if fel.tag == BUILT_MUSCLE or fel.tag in APPROXIMATED_MUSCLES:
            muscles.append(_muscle(ctx, fel, known, set(coord_map)))
            if fel.tag != BUILT_MUSCLE:
                approximated.setdefault(fel.tag, []).append(f"{muscles[-1].name!r} (line {fel.sourceline})")
        elif fel.tag == "HuntCrossleyForce":
            contact_forces.append(_hunt_crossley(ctx, fel, geom_names))
        elif fel.tag == "CoordinateLimitForce":
            clfs.append(_clf(ctx, fel, coord_map))
        else:
            raise ctx.error(fel, "unsupported force type (supported: Thelen2003Muscle, "
                                 "Millard2012EquilibriumMuscle, HuntCrossleyForce, CoordinateLimitForce)")
    names = [m.name for m in muscles]
    if len(set(names)) != len(names):
        raise ctx.error(model, "duplicate muscle names")
    return muscles, contact_forces, clfs, approximated


def read_osim(path: str | Path) -> OsimModel:
    """Parse an .osim file (OpenSim 3.x layout: joints inside bodies) into an :class:`OsimModel`.

    Raises:
        OsimError: on malformed XML, a missing required element, a dangling reference, or an element
            this reader does not support; the message names file, element, name and line.
    """
    path = Path(path)
    ctx = _Ctx(str(path))
    model = _parse_document(path, ctx)
    gravity = ctx.vec3(model, "gravity", (0.0, -9.80665, 0.0))
    credits = model.findtext("credits") or ""
    bodies, joints, known = _read_bodies(ctx, model)
    coord_map = {c.name: c for j in joints for c in j.coordinates}
    if len(coord_map) != sum(len(j.coordinates) for j in joints):
        raise ctx.error(model, "duplicate coordinate names")
    geoms = _read_contact_geometry(ctx, model, known)
    muscles, contact_forces, clfs, approximated = _read_forces(ctx, model, known, coord_map, {g.name for g in geoms})
    for cls, which in approximated.items():
        warnings.warn(f"{path}: musclewalk does not model the {cls} class; muscle(s) {', '.join(which)} are built as "
                      f"{BUILT_MUSCLE}s ({APPROXIMATED_MUSCLES[cls]})", OsimWarning, stacklevel=2)
    for cel in _elements(model.find("ConstraintSet")):
        raise ctx.error(cel, "kinematic constraints are not supported")

    return OsimModel(
        name=model.get("name", path.stem),
        source=path.name,
        gravity=gravity,
        credits=credits,
        bodies=tuple(bodies),
        joints=tuple(joints),
        muscles=tuple(muscles),
        contact_geometry=tuple(geoms),
        contact_forces=tuple(contact_forces),
        coordinate_limit_forces=tuple(clfs),
    )
