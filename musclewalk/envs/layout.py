"""The named layout of the 296-dim observation (osim-rl's ``state_desc`` for gait14dof22musc, flattened).

A layout is an ordered tuple of :class:`Block`s; each block has a name, a slice of the vector, its units and
one label per element (``"femur_r.x"``, ``"soleus_l"``, ``"knee_angle_r"``). Code that reads the observation
uses the layout (``obs[layout["joint_pos"].slice]`` or ``layout.index("joint_pos", "knee_angle_r")``), never
bare indices. The layout is serialisable (:meth:`ObservationLayout.to_list`) so encoders and datasets can store
the layout they were made with and refuse another one.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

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
            labels = tuple(str(x) for x in it.get("labels") or (str(k) for k in range(stop - start)))  # type: ignore[union-attr]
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
