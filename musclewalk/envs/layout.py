"""The named layout of the 296-dim observation (osim-rl's ``state_desc`` for gait14dof22musc, flattened).

A layout is an ordered tuple of :class:`Block`s; each block has a name, a slice of the vector, its units and
one label per element (``"femur_r.x"``, ``"soleus_l"``, ``"knee_angle_r"``). Code that reads the observation
uses the layout (``obs[layout["joint_pos"].slice]`` or ``layout.index("joint_pos", "knee_angle_r")``), never
bare indices. The layout is serialisable (:meth:`ObservationLayout.to_list`) so encoders and datasets can store
the layout they were made with and refuse another one.

The stored (dict) form and its checks live here too: :func:`canonical_layout` turns any layout (an
``ObservationLayout``, its ``to_list()``, or a list of block dicts or block objects) into plain
``[{"name", "start", "stop", "units"[, "labels"]}, ...]``; :func:`first_layout_difference` describes where two
such layouts differ, and :func:`check_compatible` raises :class:`LayoutMismatchError` when an artifact's
recorded layout or size is not the expected one.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, TypeAlias, cast, runtime_checkable

#: The 13 bodies of the observation, in osim-rl order.
BODIES: tuple[str, ...] = ("pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r",
                           "femur_l", "tibia_l", "talus_l", "calcn_l", "toes_l", "torso", "head")

#: Block names in vector order (the golden list the conformance tests check).
BLOCK_NAMES: tuple[str, ...] = (
    "body_pos", "body_vel", "body_pos_rot", "body_vel_rot",
    "muscle_fiber_force", "muscle_fiber_length", "muscle_fiber_velocity", "muscle_activation",
    "joint_pos", "joint_vel", "mass_center_pos", "mass_center_vel",
    "foot_r_force", "foot_r_torque", "foot_l_force", "foot_l_torque",
)

_XYZ = ("x", "y", "z")


@dataclass(frozen=True)
class Block:
    """One named stretch ``[start, stop)`` of the observation vector, with units and per-element labels."""

    name: str
    start: int
    stop: int
    units: str
    labels: tuple[str, ...]
    description: str = ""

    @property
    def slice(self) -> slice:
        return slice(self.start, self.stop)

    @property
    def size(self) -> int:
        return self.stop - self.start


@dataclass(frozen=True)
class ObservationLayout:
    """An ordered, contiguous sequence of blocks covering ``[0, size)``."""

    blocks: tuple[Block, ...]

    def __post_init__(self) -> None:
        pos = 0
        for b in self.blocks:
            if b.start != pos or b.stop < b.start or len(b.labels) != b.size:
                raise ValueError(f"block {b.name!r} [{b.start}, {b.stop}) with {len(b.labels)} labels does not "
                                 f"continue the layout at {pos}")
            pos = b.stop
        if len({b.name for b in self.blocks}) != len(self.blocks):
            raise ValueError("block names must be unique")

    @property
    def size(self) -> int:
        return self.blocks[-1].stop if self.blocks else 0

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.blocks)

    @property
    def labels(self) -> tuple[str, ...]:
        """One ``"block/label"`` per element, length ``size``."""
        return tuple(f"{b.name}/{lab}" for b in self.blocks for lab in b.labels)

    def __getitem__(self, name: str) -> Block:
        for b in self.blocks:
            if b.name == name:
                return b
        raise KeyError(f"no observation block {name!r}; blocks: {', '.join(self.names)}")

    def __iter__(self) -> Iterator[Block]:
        return iter(self.blocks)

    def __len__(self) -> int:
        return len(self.blocks)

    def index(self, block: str, label: str) -> int:
        """Position in the vector of element ``label`` of ``block``."""
        b = self[block]
        try:
            return b.start + b.labels.index(label)
        except ValueError:
            raise KeyError(f"block {block!r} has no element {label!r}") from None

    def structure(self) -> dict[str, int]:
        """Block name -> size, as gymnasium's MuJoCo envs give ``observation_structure``."""
        return {b.name: b.size for b in self.blocks}

    def to_list(self) -> list[dict[str, object]]:
        """JSON-ready form: ``[{"name", "start", "stop", "units", "labels"}, ...]``."""
        return [{"name": b.name, "start": b.start, "stop": b.stop, "units": b.units, "labels": list(b.labels)}
                for b in self.blocks]

    @classmethod
    def from_list(cls, items: Sequence[dict[str, object]]) -> ObservationLayout:
        blocks = []
        for it in items:
            start, stop = int(it["start"]), int(it["stop"])  # type: ignore[call-overload]
            raw_labels = cast("Iterable[object]", it.get("labels") or (str(k) for k in range(stop - start)))
            labels = tuple(str(x) for x in raw_labels)
            blocks.append(Block(str(it["name"]), start, stop, str(it.get("units", "")), labels))
        return cls(tuple(blocks))


def walk_layout(muscles: Sequence[str], coordinates: Sequence[str], bodies: Sequence[str] = BODIES,
                absolute_positions: bool = False) -> ObservationLayout:
    """The observation layout for a model with these muscles and OpenSim coordinates.

    For gait14dof22musc (22 muscles, 17 coordinates, 13 bodies) the size is 156 + 88 + 34 + 6 + 12 = 296.
    """
    rel = "ground frame" if absolute_positions else "ground axes, x and z relative to the pelvis origin"
    spec: list[tuple[str, str, tuple[str, ...], str]] = [
        ("body_pos", "m", _per_body(bodies), f"body origin positions ({rel})"),
        ("body_vel", "m/s", _per_body(bodies), "body origin linear velocities, ground frame"),
        ("body_pos_rot", "rad", _per_body(bodies), "body orientations, body-fixed XYZ Euler angles"),
        ("body_vel_rot", "rad/s", _per_body(bodies), "body angular velocities, ground frame"),
        ("muscle_fiber_force", "N", tuple(muscles), "fibre tension (tendon force / cos pennation)"),
        ("muscle_fiber_length", "m", tuple(muscles), "fibre length (rigid tendon)"),
        ("muscle_fiber_velocity", "m/s", tuple(muscles), "fibre lengthening velocity"),
        ("muscle_activation", "1", tuple(muscles), "activation in [0.01, 1]"),
        ("joint_pos", "rad | m", tuple(coordinates), f"OpenSim coordinate values (pelvis_tx/tz: {rel})"),
        ("joint_vel", "rad/s | m/s", tuple(coordinates), "OpenSim coordinate speeds"),
        ("mass_center_pos", "m", _XYZ, f"whole-body centre of mass ({rel})"),
        ("mass_center_vel", "m/s", _XYZ, "whole-body centre-of-mass velocity, ground frame"),
        ("foot_r_force", "N", _XYZ, "ground reaction force on the right foot (calcn_r + toes_r), ground frame"),
        ("foot_r_torque", "N m", _XYZ, "its moment about the calcn_r origin, ground frame"),
        ("foot_l_force", "N", _XYZ, "ground reaction force on the left foot (calcn_l + toes_l), ground frame"),
        ("foot_l_torque", "N m", _XYZ, "its moment about the calcn_l origin, ground frame"),
    ]
    assert tuple(s[0] for s in spec) == BLOCK_NAMES
    blocks, pos = [], 0
    for name, units, labels, desc in spec:
        blocks.append(Block(name, pos, pos + len(labels), units, labels, desc))
        pos += len(labels)
    return ObservationLayout(tuple(blocks))


#: Name of the optional trailing block of the reference phase (``WalkConfig.phase_observation``).
PHASE_BLOCK = "phase"


def with_phase(layout: ObservationLayout) -> ObservationLayout:
    """``layout`` followed by the 2-element block :data:`PHASE_BLOCK`: ``sin(2 pi phase)``, ``cos(2 pi phase)`` of
    the reference gait phase (phase in [0, 1))."""
    n = layout.size
    return ObservationLayout((*layout.blocks, Block(PHASE_BLOCK, n, n + 2, "1", ("sin", "cos"),
                                                    "reference gait phase: sin and cos of 2 pi phase")))


def _per_body(bodies: Sequence[str]) -> tuple[str, ...]:
    return tuple(f"{b}.{a}" for b in bodies for a in _XYZ)


# ------------------------------------------------------------------------------------ the stored (dict) form

BlockDict = dict[str, Any]
"""One block in the stored form: ``{"name": str, "start": int, "stop": int, "units": str}`` (``stop`` exclusive),
optionally ``"labels": [str, ...]`` (one per element)."""
LayoutDicts = list[BlockDict]
"""A layout in the stored form (what :func:`canonical_layout` returns, JSON-ready)."""


class BlockLike(Protocol):
    """A block given as an object: attributes ``name``, ``start``, ``stop``, ``units`` (optionally ``labels``),
    e.g. :class:`Block`."""

    @property
    def name(self) -> str: ...
    @property
    def start(self) -> int: ...
    @property
    def stop(self) -> int: ...
    @property
    def units(self) -> str: ...


@runtime_checkable
class SupportsToList(Protocol):
    """A layout object that gives its stored form with ``to_list()``, e.g. :class:`ObservationLayout`."""

    def to_list(self) -> Sequence[Mapping[str, Any]]: ...


LayoutLike: TypeAlias = SupportsToList | Sequence[Mapping[str, Any] | BlockLike]
"""What layout arguments accept: a sequence of block dicts (or block objects), or an object with ``to_list()``."""
_BLOCK_KEYS = ("name", "start", "stop", "units")


class LayoutMismatchError(ValueError):
    """An artifact made on one observation layout (or size) is used with observations of another."""


def _block_dict(i: int, b: Any) -> BlockDict:
    get = b.__getitem__ if isinstance(b, Mapping) else lambda k: getattr(b, k)
    try:
        blk: BlockDict = {"name": str(get("name")), "start": int(get("start")), "stop": int(get("stop"))}
        blk["units"] = str(get("units"))
    except (KeyError, AttributeError, TypeError, ValueError) as exc:
        raise ValueError(f"layout block {i} ({b!r}) needs keys name, start, stop, units") from exc
    if not 0 <= blk["start"] < blk["stop"]:
        raise ValueError(f"layout block {i} {blk} needs 0 <= start < stop")
    labels = b.get("labels") if isinstance(b, Mapping) else getattr(b, "labels", None)
    if labels is not None:
        blk["labels"] = [str(x) for x in labels]
    return blk


def canonical_layout(layout: LayoutLike) -> LayoutDicts:
    """Plain, JSON-ready copy of an observation layout.

    Accepts a sequence of blocks -- mappings or objects with attributes ``name``, ``start``, ``stop``, ``units``
    and optionally ``labels`` (per-element names) -- or an object with ``to_list()`` (e.g.
    :class:`ObservationLayout`). Returns ``[{"name", "start", "stop", "units"[, "labels"]}, ...]``; a block
    without those keys, or with ``start >= stop`` or a negative ``start``, is a ValueError naming it.
    """
    blocks = layout.to_list() if isinstance(layout, SupportsToList) else layout
    return [_block_dict(i, b) for i, b in enumerate(blocks)]


def layout_size(layout: LayoutLike) -> int:
    """Observation size a layout describes: the largest ``stop`` (0 for an empty layout)."""
    return max((b["stop"] for b in canonical_layout(layout)), default=0)


def _summary(b: BlockDict | None) -> str:
    if b is None:
        return "<no block>"
    return str({k: b[k] for k in _BLOCK_KEYS})


def first_layout_difference(artifact: LayoutDicts, expected: LayoutDicts) -> str | None:
    """Human-readable description of the first block where two canonical layouts differ, or None.

    Blocks are compared on name, start, stop and units, and on their element labels when both carry labels.
    """
    for i in range(max(len(artifact), len(expected))):
        a = artifact[i] if i < len(artifact) else None
        e = expected[i] if i < len(expected) else None
        detail = ""
        if a is not None and e is not None and all(a[k] == e[k] for k in _BLOCK_KEYS):
            la, le = a.get("labels"), e.get("labels")
            if la is None or le is None or la == le:
                continue
            k = next((j for j, (x, y) in enumerate(zip(la, le)) if x != y), min(len(la), len(le)))
            detail = (
                f"; element labels differ at {k}: artifact {la[k] if k < len(la) else '<none>'!r}, "
                f"expected {le[k] if k < len(le) else '<none>'!r}"
            )
        return (
            f"block {i}: artifact has {_summary(a)}, expected {_summary(e)}{detail} "
            f"(artifact {len(artifact)} blocks / {layout_size(artifact)} dims, "
            f"expected {len(expected)} blocks / {layout_size(expected)} dims)"
        )
    return None


def layout_difference(recorded: LayoutLike, expected: LayoutLike) -> str | None:
    """:func:`first_layout_difference` of two layouts in any form (:func:`canonical_layout` of each first)."""
    return first_layout_difference(canonical_layout(recorded), canonical_layout(expected))


def check_compatible(
    subject: str,
    layout: LayoutDicts | None,
    input_dim: int,
    expected_layout: LayoutLike | None = None,
    expected_input_dim: int | None = None,
) -> None:
    """Raise :class:`LayoutMismatchError` if an artifact (its recorded canonical ``layout``, or None if it records
    none, and its observation size ``input_dim``) does not fit ``expected_layout`` / ``expected_input_dim``
    (either None: not checked). ``subject`` names the artifact in the message (``"encoder at runs/ae66"``)."""
    if expected_input_dim is not None and int(expected_input_dim) != input_dim:
        raise LayoutMismatchError(
            f"{subject} takes {input_dim}-dim observations, expected {int(expected_input_dim)}-dim"
        )
    if expected_layout is not None:
        exp = canonical_layout(expected_layout)
        if layout is None:
            raise LayoutMismatchError(
                f"{subject} records no observation layout, expected {len(exp)} blocks / "
                f"{layout_size(exp)} dims starting {exp[0] if exp else '<no block>'}"
            )
        diff = first_layout_difference(layout, exp)
        if diff is not None:
            raise LayoutMismatchError(f"{subject} was fitted on a different observation layout: {diff}")
